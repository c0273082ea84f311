// The register stage's parts on synthetic data: frame conventions, the leave-one-out relit
// model, the robust model's shadow handling, the turntable model with a static background,
// Gauss-Newton and ECC alignment, registration.json.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "capture/base/error.h"
#include "register/align.h"
#include "register/ecc.h"
#include "register/registration_io.h"
#include "register/relit_model.h"
#include "register/transform.h"
#include "register/turntable_model.h"
#include "tests/register/register_test_util.h"

namespace ptm::reg {
namespace {

// Double-precision algebra on well-conditioned problems: agreement to rounding.
constexpr double kExact = 1e-9;
// Float sample matrices (relit_model.h stores samples as float): ~1e-7 relative, summed.
constexpr double kFloatExact = 1e-4;

std::vector<Eigen::Vector3d> SpiralLights(int n) {
  std::vector<Eigen::Vector3d> l;
  for (int i = 0; i < n; ++i) {
    const double z = 0.25 + 0.7 * i / (n - 1), a = i * 2.399963, r = std::sqrt(1 - z * z);
    l.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return l;
}

// A smooth random texture with edges, CV_32F in [0.1, 0.9].
cv::Mat Texture(cv::Size size, unsigned seed) {
  cv::Mat noise(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 1);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3);
  cv::normalize(noise, noise, 0.1, 0.9, cv::NORM_MINMAX);
  cv::circle(noise, cv::Point(size.width / 3, size.height / 3), size.height / 6, 0.85, -1, cv::LINE_AA);
  cv::rectangle(noise, cv::Rect(size.width / 2, size.height / 2, size.width / 4, size.height / 5),
                0.15, -1, cv::LINE_AA);
  return noise;
}

TEST(Transform, TurntableMatchesTheSimulatorsSampling) {
  // The simulator: camera pixel (c, r) of an image turned by `a` sees the object point
  // (cx + cos(-a) dx - sin(-a) dy, cy - (sin(-a) dx + cos(-a) dy)), dx = c - cx, dy = cy - r.
  const Eigen::Vector2d centre(103.5, 71.25);
  const double a = 23.0 * std::numbers::pi / 180, ca = std::cos(-a), sa = std::sin(-a);
  const cv::Matx33d m = TurntableReferenceFromImage(23.0, centre);
  for (const cv::Point2d& p : {cv::Point2d(0, 0), cv::Point2d(250, 10), cv::Point2d(40, 170)}) {
    const double dx = p.x - centre.x(), dy = centre.y() - p.y;
    const cv::Point2d q = Apply(m, p);
    EXPECT_NEAR(q.x, centre.x() + ca * dx - sa * dy, kExact);
    EXPECT_NEAR(q.y, centre.y() - (sa * dx + ca * dy), kExact);
  }
  EXPECT_NEAR(RotationDeg(m), 23.0, kExact);
  // Counter-clockwise with y up: +x turns toward +y.
  EXPECT_NEAR(RotateAboutZ({1, 0, 0.5}, 90).y(), 1, kExact);
}

TEST(Transform, ScalesKeepPixelCentres) {
  const cv::Matx33d m = TurntableReferenceFromImage(10, {50, 40});
  const cv::Matx33d back = ScaleTransform(ScaleTransform(m, 0.25), 4);
  EXPECT_LT(CornerDisplacement(m, back, {200, 150}).max_px, kExact);
  // Half size with INTER_AREA: full pixel f sits at working pixel (f + 0.5) / 2 - 0.5.
  const cv::Matx33d shift(1, 0, 2, 0, 1, 0, 0, 0, 1);
  EXPECT_NEAR(ScaleTransform(shift, 0.5)(0, 2), 1.0, kExact);
}

TEST(RelitModel, LeaveOneOutEqualsAFitWithoutTheImage) {
  const std::vector<Eigen::Vector3d> lights = SpiralLights(12);
  for (RelitBasis basis : {RelitBasis::kLinear, RelitBasis::kQuadratic}) {
    const Eigen::MatrixXf w = LeaveOneOutWeights(lights, basis);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(0, 1);
    Eigen::VectorXd y(12);
    for (int i = 0; i < 12; ++i) y(i) = u(rng);
    const int k = RelitTerms(basis), left_out = 5;
    Eigen::MatrixXd a(11, k);
    Eigen::VectorXd b(11);
    auto row = [&](const Eigen::Vector3d& l) {
      Eigen::VectorXd r(k);
      if (basis == RelitBasis::kLinear) r << 1, l.x(), l.y(), l.z();
      else r << l.x() * l.x(), l.y() * l.y(), l.x() * l.y(), l.x(), l.y(), 1;
      return r;
    };
    for (int i = 0, j = 0; i < 12; ++i)
      if (i != left_out) a.row(j) = row(lights[static_cast<size_t>(i)]).transpose(), b(j++) = y(i);
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
    const double expected = row(lights[left_out]).dot(x);
    EXPECT_NEAR(w.row(left_out).cast<double>().dot(y), expected, kFloatExact) << ToString(basis);
    EXPECT_EQ(w(left_out, left_out), 0);
  }
}

TEST(RelitModel, RobustDropsShadowedSamplesAndPredictsLambert) {
  const std::vector<Eigen::Vector3d> lights = SpiralLights(16);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  SampleMatrix y(1, 16);
  for (int k = 0; k < 16; ++k) y(0, k) = static_cast<float>(0.6 * std::max(0.0, normal.dot(lights[static_cast<size_t>(k)])));
  const int shadowed = 7;
  y(0, shadowed) = 0.004f;  // A cast shadow: lit by the model, dark in the image.
  SampleMatrix pred;
  UseMatrix use;
  PredictSamples(y, lights, {}, &pred, &use);
  EXPECT_EQ(use(0, shadowed), 0);
  const double lambert = 0.6 * std::max(0.0, normal.dot(lights[shadowed]));
  // Exact Lambert data apart from the shadow: the prediction is the shading to rounding.
  EXPECT_NEAR(pred(0, shadowed), lambert, kFloatExact);
  for (int k = 0; k < 16; ++k)
    if (use(0, k)) {
      EXPECT_NEAR(pred(0, k), y(0, k), kFloatExact) << k;
    }
}

TEST(RelitModel, TooFewLightsIsANumericalError) {
  EXPECT_THROW(LeaveOneOutWeights(SpiralLights(4), RelitBasis::kLinear), NumericalError);
}

TEST(TurntableModel, RecoversCentreAndAnglesDespiteAStaticBackground) {
  const Eigen::Vector2d centre(140.3, 95.7);
  const std::vector<double> angles = {0, 4, -7, 12, 25, 40};
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> x(0, 280), yy(0, 190);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<PairEvidence> pairs;
  for (size_t i = 1; i < angles.size(); ++i) {
    PairEvidence e{static_cast<int>(i), 0, {}, {}, 0.1};
    for (int k = 0; k < 60; ++k) {
      const cv::Point2d p(x(rng), yy(rng));
      // A third of the matches sit on a background that does not turn: p matches p.
      const cv::Point2d q = k % 3 == 0 ? p : Apply(TurntableReferenceFromImage(angles[i], centre), p);
      e.pa.push_back(p), e.pb.push_back(q + cv::Point2d(noise(rng), noise(rng)));
    }
    pairs.push_back(e);
  }
  std::vector<double> start(angles.size(), 0);
  for (size_t i = 1; i < angles.size(); ++i) start[i] = angles[i] + 1.5;
  const TurntableFit fit = FitTurntable(0, {150, 100}, start, pairs, {}, {});
  ASSERT_TRUE(fit.usable) << fit.report;
  // 40 inliers of 0.1 px per image at ~100 px radius: one sigma of an angle is
  // 0.1 / (100 sqrt(40)) rad = 0.009 degrees, of the centre about 0.02 px. Three sigmas:
  EXPECT_LT((fit.center_px - centre).norm(), 0.06) << fit.report;
  for (size_t i = 1; i < angles.size(); ++i) EXPECT_NEAR(fit.angles_deg[i], angles[i], 0.027) << i;
}

TEST(Align, GaussNewtonAndEccRecoverAKnownTurn) {
  const cv::Size size(200, 160);
  const cv::Mat reference = Texture(size, 1);
  const cv::Matx33d truth = TurntableReferenceFromImage(2.0, {97, 83});
  cv::Mat image;  // image(x) = reference(truth x).
  cv::warpAffine(reference, image, ToMat(truth, 2), size, cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
  cv::Mat trusted(size, CV_8U, cv::Scalar(0));
  cv::circle(trusted, cv::Point(100, 80), 60, 255, -1);
  const cv::Matx33d start = TurntableReferenceFromImage(1.2, {99, 81});
  // Noise-free but resampled (cubic) data: Gauss-Newton lands within a few thousandths of a
  // pixel; ECC's own Gaussian pre-filter changes both images and costs about 0.02 px.
  constexpr double kResampledPx = 0.05;
  AlignOptions ao;
  ao.steps = 20;
  const AlignResult gn = AlignToPrediction(image, reference, trusted, start, ao);
  ASSERT_TRUE(gn.converged) << gn.reason;
  EXPECT_LT(CornerDisplacement(gn.reference_from_image, truth, size).max_px, kResampledPx);
  EXPECT_GT(gn.score, 0.99);
  const EccResult ecc = RunEcc(image, reference, trusted, start, {});
  ASSERT_TRUE(ecc.converged) << ecc.reason;
  EXPECT_LT(CornerDisplacement(ecc.reference_from_image, truth, size).max_px, kResampledPx);
}

// Appends image img_<k>.png of a 64x48 turntable capture, turned by `angle` about the image
// centre, to the capture and to its registration (status ok).
void AddTurnedImage(const std::filesystem::path& dir, double angle, Capture* capture, RegisterResult* result) {
  capture->kind = CaptureKind::kTurntable;
  result->size = {64, 48};
  CaptureImage c;
  c.path = dir / ("img_" + std::to_string(capture->images.size()) + ".png");
  capture->images.push_back(c);
  ImageRegistration r;
  r.path = c.path;
  r.turntable_deg = angle;
  r.reference_from_image = TurntableReferenceFromImage(angle, {31.5, 23.5});
  result->images.push_back(r);
}

// A lamp at a position turns into the object frame as its direction does: on a turntable about
// the image centre, the registered capture's position is the object-frame light times the
// lamp's distance (the direction from the centre point, turned).
TEST(RegistrationFile, LampPositionsTurnWithTheirLights) {
  test::RegisterTempDir dir;
  Capture capture;
  RegisterResult result;
  const Eigen::Vector3d light = Eigen::Vector3d(0.5, -0.3, 0.8).normalized();
  for (double angle : {0.0, 20.0, -35.0}) {
    AddTurnedImage(dir.path(), angle, &capture, &result);
    capture.images.back().light_in_camera = light;
    capture.images.back().light_position_in_camera = 300 * light;
  }
  const Capture registered = RegisteredCapture(capture, result, dir / "out");
  for (const CaptureImage& image : registered.images) {
    ASSERT_TRUE(image.light_position_in_object && image.light_in_object);
    EXPECT_LT((*image.light_position_in_object - 300 * *image.light_in_object).norm(), 1e-9)
        << *image.light_position_in_object << " / " << *image.light_in_object;
  }
}

TEST(RegistrationFile, RoundTripsAndRejectsNewerVersions) {
  test::RegisterTempDir dir;
  Capture capture;
  RegisterResult result;
  for (int i = 0; i < 2; ++i) AddTurnedImage(dir.path(), 3.5 * i, &capture, &result);
  result.images[1].status = RegisterStatus::kFallback;
  result.images[1].reason = "ECC did not converge";
  result.summary.center_px = Eigen::Vector2d(31.5, 23.5);
  const nlohmann::json j = RegistrationJson(result, capture, dir / "capture.json", dir.path(), {});
  std::ofstream(dir / "registration.json") << j.dump(2);
  const RegistrationFile f = ReadRegistration(dir / "registration.json");
  ASSERT_EQ(f.images.size(), 2u);
  EXPECT_EQ(f.images[1].status, RegisterStatus::kFallback);
  EXPECT_EQ(f.images[1].reason, "ECC did not converge");
  EXPECT_NEAR(*f.images[1].turntable_deg, 3.5, kExact);
  EXPECT_LT(CornerDisplacement(f.images[1].reference_from_image, result.images[1].reference_from_image,
                               result.size).max_px, kExact);
  nlohmann::json newer = j;
  newer["format_version"] = kRegistrationFormatVersion + 1;
  std::ofstream(dir / "newer.json") << newer.dump();
  try {
    ReadRegistration(dir / "newer.json");
    FAIL() << "a newer version was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("newer.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ptm::reg
