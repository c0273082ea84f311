// Hard cases of the fit, each on its own minimal simulated scene (24x16, one bump): lights
// clustered in one direction, one elevation ring under automatic basis choice, one arc, fewer
// than six images, grazing lights, black and saturated samples mixed per pixel, and 16-bit and
// float photographs of huge range. Each asserts a finite, bounded model or a specific error,
// and reports the light matrix's condition number where conditioning is the point.
//
// (One ring with an explicit basis, non-finite samples, black and saturated rows of synthetic
// data, and too few lights for an explicit basis are in tests/fit/fitter_test.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "capture/base/error.h"
#include "tests/hard_cases/hard_cases_util.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
using hard::FromAzEl;

// Every model must be bounded by what its light matrix allows: a render at light l is
// w(l) . (P y) with P the (regularised) pseudo-inverse, so |render| <= |w(l)| |P| |y|, with
// |P| = 1 / s_min unregularised and at most 1 / (2 lambda) regularised (the filter
// s / (s^2 + lambda^2) peaks there), and |y| <= sqrt(N) for N samples of at most full scale.
// A model beyond that bound did not come from the documented fit (overflow, a lost guard).
double ConditioningBound(const FitSummary& s, const std::vector<Eigen::Vector3d>& lights) {
  const Eigen::VectorXd& sv = s.solve.singular_values;
  const double pinv_norm = s.solve.lambda > 0 ? 1 / (2 * s.solve.lambda) : 1 / sv(sv.size() - 1);
  double w_norm = 0;
  for (const Eigen::Vector3d& l : lights) {
    double w[kMaxTerms];
    EvalBasis(s.basis, l, w);
    w_norm = std::max(w_norm, Eigen::Map<Eigen::VectorXd>(w, BasisTerms(s.basis)).norm());
  }
  return w_norm * pinv_norm * std::sqrt(static_cast<double>(s.images));
}

// Where the light set is exactly degenerate (a ring, an arc, a tight cluster), regularisation
// removes the directions the lights do not see, and what is left extrapolates like an ordinary
// fit: at most a few full scales anywhere on the hemisphere. Unregularised, the same fits
// reach 1 / s_min, 1e5 to 1e17 here; 20 full scales separates the two by four orders of
// magnitude and leaves room for a quadratic's honest extrapolation.
constexpr double kRegularisedRender = 20;
// Regularisation must cost little at the capture lights: against the same fit regularised a
// thousand times more gently (max_condition 1e8, which still damps the exactly lost directions),
// 1e-3 of full scale, the bias bound of fitter_test.cpp's ring case.
constexpr double kRegularisationCost = 1e-3;

FitOptions Basis(const std::string& basis) {
  FitOptions o;
  o.basis = basis;
  return o;
}

// Finite, within the conditioning bound and, where `regularised_bound`, within kRegularisedRender.
// Returns the largest render.
double ExpectFiniteAndBounded(const Model& m, const FitSummary& s, bool regularised_bound) {
  EXPECT_TRUE(hard::AllFinite(m)) << BasisName(s.basis);
  const double largest = hard::LargestRender(m, hard::ViewerLights());
  ::testing::Test::RecordProperty("largest_render_" + BasisName(s.basis), std::to_string(largest));
  EXPECT_LE(largest, ConditioningBound(s, hard::ViewerLights())) << BasisName(s.basis);
  if (regularised_bound) {
    EXPECT_LE(largest, kRegularisedRender) << BasisName(s.basis);
  }
  return largest;
}

// The regularised fit's residual at the capture lights against a gentler regularisation's.
void ExpectRegularisationCostsLittle(const std::filesystem::path& capture, const FitOptions& o,
                                     const FitSummary& s) {
  FitOptions gentle = o;
  gentle.solve.max_condition = 1e8;
  Model m;
  const FitSummary reference = hard::FitCapture(capture, gentle, &m);
  EXPECT_LT(s.residual_max, reference.residual_max + kRegularisationCost) << BasisName(s.basis);
}

bool HasWarning(const FitSummary& s, const std::string& text) {
  for (const std::string& w : s.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

// Twelve lamps within 1.5 degrees of one direction: every basis term but the constant and the
// two slopes is nearly collinear with them.
// Rank-deficient lights under a fixed basis (PTM, HSH-9): the condition number is past the
// guard, the fit warns naming it, regularises to a finite bounded model, and the
// regularisation costs little at the capture's own lights.
void ExpectRegularisedWithAWarning(const std::filesystem::path& capture) {
  for (const std::string basis : {"ptm", "hsh9"}) {
    Model m;
    const FitSummary s = hard::FitCapture(capture, Basis(basis), &m);
    hard::ReportCondition(s);
    EXPECT_GT(s.solve.condition, LightSolveOptions().max_condition) << basis;
    EXPECT_TRUE(HasWarning(s, "condition number")) << basis;
    ExpectFiniteAndBounded(m, s, true);
    ExpectRegularisationCostsLittle(capture, Basis(basis), s);
  }
}

TEST(FitHardCases, ClusteredLightsAreRegularisedAndStayBounded) {
  test::TempDir dir;
  std::vector<Eigen::Vector3d> lights;
  for (int i = 0; i < 12; ++i)
    lights.push_back(FromAzEl(40 + 1.5 * std::cos(i * 0.52), 50 + 1.5 * std::sin(i * 0.52)));
  const auto capture = hard::Simulate(dir.path(), hard::Scene(hard::ListLights(lights)));
  ExpectRegularisedWithAWarning(capture);
  // Automatic choice steers clear: it takes a basis whose condition passes the guard.
  Model automatic;
  const FitSummary a = hard::FitCapture(capture, Basis("auto"), &automatic);
  hard::ReportCondition(a);
  EXPECT_LE(a.solve.condition, LightSolveOptions().max_condition);
  EXPECT_EQ(a.solve.lambda, 0);
  for (const BasisScore& b : a.scores) {
    if (b.basis == a.basis) {
      EXPECT_TRUE(b.eligible);
    }
  }
  ExpectFiniteAndBounded(automatic, a, true);
  FitOptions strict = Basis("ptm");
  strict.solve.fail_if_ill_conditioned = true;
  Model m;
  try {
    hard::FitCapture(capture, strict, &m);
    FAIL() << "clustered lights fitted without complaint";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("ill-conditioned"), std::string::npos) << e.what();
  }
}

// One ring of lamps at 35 degrees: lu^2 + lv^2 is constant (PTM) and so is theta (HSH), so no
// basis is well conditioned; automatic choice must still give a bounded model, with the
// condition number of every candidate in the report.
TEST(FitHardCases, OneElevationRingUnderAutomaticBasisChoice) {
  test::TempDir dir;
  const auto capture = hard::Simulate(
      dir.path(),
      hard::Scene(R"({"type": "rings", "rings": [{"elevation_deg": 35, "count": 16}]})"));
  Model m;
  const FitSummary s = hard::FitCapture(capture, Basis("auto"), &m);
  hard::ReportCondition(s);
  ASSERT_EQ(s.scores.size(), 4u);
  for (const BasisScore& b : s.scores) {
    EXPECT_FALSE(b.eligible) << BasisName(b.basis);
    // HSH-16 needs 16 + 3 lights for cross-validation; the others are refused for conditioning.
    if (b.basis == Basis::kHsh16) {
      EXPECT_NE(b.reason.find("needs at least"), std::string::npos) << b.reason;
    } else {
      EXPECT_GT(b.condition, LightSolveOptions().max_condition) << BasisName(b.basis);
      EXPECT_NE(b.reason.find("ill-conditioned"), std::string::npos) << b.reason;
    }
  }
  EXPECT_TRUE(HasWarning(s, "no basis passes")) << s.warnings.size();
  EXPECT_TRUE(HasWarning(s, "condition number")) << s.warnings.size();
  ExpectFiniteAndBounded(m, s, true);
  ExpectRegularisationCostsLittle(capture, Basis(BasisName(s.basis)), s);
}

// A lamp on one arc (the x-z plane): lv = 0 and sin(phi) = 0 for every light, so the PTM terms
// in lv and the HSH terms in sin(phi) are not seen at all.
TEST(FitHardCases, OneArcOfLightsIsRegularisedAndStaysBounded) {
  test::TempDir dir;
  const auto capture = hard::Simulate(
      dir.path(),
      hard::Scene(
          R"({"type": "arc", "count": 15, "azimuth_deg": 0, "min_elevation_deg": 10, "max_elevation_deg": 170})"));
  ExpectRegularisedWithAWarning(capture);
  FitOptions strict = Basis("hsh9");
  strict.solve.fail_if_ill_conditioned = true;
  Model m;
  EXPECT_THROW(hard::FitCapture(capture, strict, &m), NumericalError);
}

// Fewer than six photographs: with four or five the automatic choice falls back to HSH-4 (the
// cross-validation guard wants terms + 3) and says so; below four nothing can be fitted and the
// error says how many lights there are.
TEST(FitHardCases, FewerThanSixImages) {
  for (int n : {1, 3, 4, 5}) {
    test::TempDir dir;
    const auto capture = hard::Simulate(
        dir.path(), hard::Scene(R"({"type": "spiral", "count": )" + std::to_string(n) + "}"));
    Model m;
    if (n < 4) {
      try {
        hard::FitCapture(capture, Basis("auto"), &m);
        FAIL() << n << " images fitted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(std::to_string(n) + " lights are too few"),
                  std::string::npos)
            << e.what();
      }
      continue;
    }
    const FitSummary s = hard::FitCapture(capture, Basis("auto"), &m);
    hard::ReportCondition(s);
    EXPECT_EQ(s.basis, Basis::kHsh4) << n;
    EXPECT_TRUE(HasWarning(s, "no basis passes")) << n;
    ExpectFiniteAndBounded(m, s, true);
    EXPECT_THROW(hard::FitCapture(capture, Basis("ptm"), &m), InputError) << n;
  }
}

// Lamps 1 to 5 degrees above the horizon (z < 0.09): PTM sees lu^2 + lv^2 close to 1 (nearly a
// ring), HSH clamps theta at pi/2 - 0.04 so the lowest lamps coincide in theta. One more light
// given exactly at the horizon and one below it (z < 0, as a badly measured .lp has them).
TEST(FitHardCases, GrazingLightsGiveABoundedModel) {
  test::TempDir dir;
  const auto capture = hard::Simulate(
      dir.path(),
      hard::Scene(
          R"({"type": "spiral", "count": 18, "min_elevation_deg": 1, "max_elevation_deg": 5})"));
  Capture c = ReadCapture(capture);
  std::vector<std::filesystem::path> images;
  std::vector<Eigen::Vector3d> lights = c.LightsInObject(capture.string());
  for (const CaptureImage& im : c.images) images.push_back(im.path);
  for (const Eigen::Vector3d& l : lights) ASSERT_LT(l.z(), 0.1);
  lights[0] = Eigen::Vector3d(lights[0].x(), lights[0].y(), 0).normalized();
  lights[1] = Eigen::Vector3d(lights[1].x(), lights[1].y(), -0.05).normalized();
  for (const std::string basis : {"ptm", "hsh4", "hsh9", "hsh16", "auto"}) {
    FitOptions o = Basis(basis);
    o.quiet = true;
    Model m;
    const FitSummary s = FitModel(images, lights, o, &m);
    hard::ReportCondition(s);
    EXPECT_TRUE(std::isfinite(s.solve.condition) || s.solve.lambda > 0) << basis;
    // Not exactly degenerate, so only the conditioning bound applies: extrapolating from a
    // 4-degree band to the zenith is ill-posed, and HSH-9 and HSH-16 reach tens to a hundred
    // full scales overhead (reported as largest_render_*).
    const double largest = ExpectFiniteAndBounded(m, s, false);
    std::printf("  largest render on the hemisphere %.3g\n", largest);
  }
}

// Cast shadows (the bump's far side is black at the low lamps), a black painted disc (black in
// every photo) and an exposure gain (clipped wherever n . l > 0.44), in one 8-bit
// capture: samples of one pixel are black in some photos and saturated in others. Every
// factoring must stay finite and bounded, and the disc, all zeros in every photo, must render
// black at every light (any linear fit of zeros is zero).
TEST(FitHardCases, BlackAndSaturatedSamplesMixedPerPixel) {
  test::TempDir dir;
  const auto capture = hard::Simulate(
      dir.path(),
      hard::Scene(
          R"({"type": "spiral", "count": 24, "min_elevation_deg": 8, "max_elevation_deg": 80})",
          R"("shadows": {"strength": 1}, "exposure": {"gain": 2.5})",
          R"({"color": [0.9, 0.6, 0.3], "regions": [{"shape": "disc", "center_px": [4, 4],
                      "radius_px": 2.5, "color": [0, 0, 0]}]})"));
  for (Factoring f :
       {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane}) {
    FitOptions o = Basis("auto");
    o.factoring = f;
    Model m;
    const FitSummary s = hard::FitCapture(capture, o, &m);
    ASSERT_TRUE(hard::AllFinite(m)) << FactoringName(f);
    // Clipped samples are fitted as "at least full scale" (rgb), so a bound on the data does
    // not bound the model; twice the regularised bound is the sanity check here.
    EXPECT_LE(hard::LargestRender(m, hard::ViewerLights()), 2 * kRegularisedRender)
        << FactoringName(f);
    // Pixel (4, 4), the centre of the black disc.
    float w[kMaxTerms], rgb[3];
    for (const Eigen::Vector3d& l : hard::ViewerLights()) {
      EvalBasis(m.basis, l, w);
      EvalPixel(m, 4 * 24 + 4, w, rgb);
      for (int c = 0; c < 3; ++c) ASSERT_LT(std::abs(rgb[c]), 0.5 / 255) << FactoringName(f);
    }
    EXPECT_GT(s.residual_samples, 0);
  }
}

// 16-bit photographs spanning more than four decades: a dark disc at 3e-4 of the albedo (about
// 40 counts at its brightest) beside bright pixels clipped by an exposure gain. The dark pixel's
// fit is as good, relative to its own signal, as a bright unclipped pixel's: a per-pixel linear
// fit scales with the data; only 16-bit rounding (half a count) comes on top.
TEST(FitHardCases, SixteenBitPhotosOfHugeRange) {
  test::TempDir dir;
  const auto capture = hard::Simulate(
      dir.path(),
      hard::Scene(
          R"({"type": "spiral", "count": 30, "min_elevation_deg": 15, "max_elevation_deg": 85})",
          R"("exposure": {"gain": 3}, "output": {"format": "png", "bit_depth": 16})",
          R"({"color": [0.6, 0.5, 0.4], "regions": [{"shape": "disc", "center_px": [4, 4],
                      "radius_px": 2.5, "color": [3e-4, 3e-4, 3e-4]}]})"));
  Model m;
  const FitSummary s = hard::FitCapture(capture, Basis("auto"), &m);
  hard::ReportCondition(s);
  EXPECT_EQ(m.value_max, 65535);
  ExpectFiniteAndBounded(m, s, true);
  const Capture c = ReadCapture(capture);
  const std::vector<Eigen::Vector3d> lights = c.LightsInObject(capture.string());
  std::vector<double> photo_values, model_values;
  for (size_t i = 0; i < lights.size(); ++i) {
    const cv::Mat photo = cv::imread(c.images[i].path.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(photo.depth(), CV_16U);
    photo_values.push_back(photo.at<cv::Vec3w>(4, 4)[1] / 65535.0);
    float w[kMaxTerms], rgb[3];
    EvalBasis(m.basis, lights[i], w);
    EvalPixel(m, 4 * 24 + 4, w, rgb);
    model_values.push_back(rgb[1]);
  }
  const double peak = *std::max_element(photo_values.begin(), photo_values.end());
  ASSERT_GT(peak, 0);
  ASSERT_LT(peak, 1e-3);  // The case really is dark: at most 66 counts.
  double worst = 0;
  for (size_t i = 0; i < lights.size(); ++i)
    worst = std::max(worst, (std::abs(model_values[i] - photo_values[i]) - 0.5 / 65535) / peak);
  // Relative to the pixel's peak: the basis's own misfit of a Lambertian flank, a few percent as
  // at any bright unclipped pixel; 10% would still be far from "lost in the rounding".
  EXPECT_LT(worst, 0.10);
  ::testing::Test::RecordProperty("dark_pixel_relative_error", std::to_string(worst));
}

// Float photographs whose pixels span 10^-30 to 10^30 (and one at 10^38, near the largest
// float): data that are exactly a PTM polynomial times a per-pixel scale. The fit is linear per
// pixel, so each pixel must come back to float precision relative to its own scale, and nothing
// may overflow to infinity.
TEST(FitHardCases, FloatPhotosOfHugeRange) {
  test::TempDir dir;
  const int width = 8, height = 8;
  const auto scale = [&](int r, int c) {
    const int k = r * width + c;
    return k == width * height - 1 ? 1e38 : std::pow(10.0, -30 + 60.0 * k / (width * height - 2));
  };
  const auto lights = test::HemisphereLights(30);
  const auto images = test::WriteImages(
      dir.path(), width, height, lights, [&](int r, int c, const Eigen::Vector3d& l, float* rgb) {
        const double v = 0.5 + 0.3 * l.x() + 0.2 * l.y() - 0.1 * l.x() * l.x();
        for (int k = 0; k < 3; ++k) rgb[k] = static_cast<float>(scale(r, c) * v * (1 - 0.2 * k));
      });
  for (const std::string basis : {"ptm", "auto"}) {
    FitOptions o = Basis(basis);
    o.quiet = true;
    Model m;
    const FitSummary s = FitModel(images, lights, o, &m);
    hard::ReportCondition(s);
    EXPECT_EQ(m.value_max, 1);
    ASSERT_TRUE(hard::AllFinite(m)) << basis;
    double worst = 0;
    for (const Eigen::Vector3d& l : lights) {
      float w[kMaxTerms], rgb[3];
      EvalBasis(m.basis, l, w);
      const double v = 0.5 + 0.3 * l.x() + 0.2 * l.y() - 0.1 * l.x() * l.x();
      for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
          EvalPixel(m, static_cast<size_t>(r) * width + c, w, rgb);
          worst = std::max(worst, std::abs(rgb[0] / scale(r, c) - v));
        }
    }
    // Float (2^-24 relative) through a 30-light product and a 6- to 16-term render: 1e-5, the
    // noise-free recovery bound of fitter_test.cpp, relative to each pixel's scale.
    EXPECT_LT(worst, 1e-5) << basis;
  }
}

}  // namespace
}  // namespace ptm
