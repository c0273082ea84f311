// The register stage on small simulated turntable scenes: accuracy against the truth, lights in
// the object frame, and the hard cases (a black and a textureless image, the reference failing,
// half turns, a static textured background, images of different sizes).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/lp.h"
#include "register/register.h"
#include "register/registration_io.h"
#include "tests/register/register_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

// The small scene (200x150, 16 images) has a fifth of the benchmark's pixels and 40% of its
// images; measured there 0.04-0.06 px mean and under 0.2 px worst. The limits leave room for
// another compiler's rounding, and still fail for anything that is actually misregistered
// (a wrong centre or a wrong sign is pixels).
constexpr double kSmallSceneMeanPx = 0.15;
constexpr double kSmallSceneWorstPx = 0.5;
// Feature-only starts (no nominal angles) on half turns: the same refinement follows.
constexpr double kHalfTurnWorstPx = 0.5;

RegisterOptions Quiet() {
  RegisterOptions o;
  o.quiet = true;
  o.overlays = false;
  return o;
}

fs::path SmallScene(const test::RegisterTempDir& dir, const std::string& turntable = "\"max_deg\": 15") {
  return test::SimulateScene(dir.path(), test::TurntableScene(200, 150, 16, turntable, 72));
}

TEST(Scenes, TurntableToATenthOfAPixelWithLightsInTheObjectFrame) {
  test::RegisterTempDir dir;
  const fs::path cap_path = SmallScene(dir);
  Capture capture = ReadCapture(cap_path);
  test::PerturbNominal(&capture, 0.5);
  RegisterOptions o = Quiet();
  o.center_px = Eigen::Vector2d(100.2, 74.9);  // 0.7 px from the truth (99.5, 74.5).
  const RegisterResult r = RegisterImages(capture, o);
  EXPECT_EQ(r.summary.ok, 16) << r.summary.methods << test::NotOk(r);
  const test::CornerStats e = test::CornerErrors(r, test::ReadTruth(dir / "sim"));
  EXPECT_LT(e.mean_px, kSmallSceneMeanPx);
  EXPECT_LT(e.max_px, kSmallSceneWorstPx);
  ASSERT_TRUE(r.summary.center_px);
  // The centre only matters through (I - R(angle)) error: at the largest turn, 15 degrees
  // (0.26 rad), a centre 0.6 px off moves pixels by 0.15 px, the mean limit above.
  constexpr double kCentrePx = 0.6;
  EXPECT_LT((*r.summary.center_px - Eigen::Vector2d(99.5, 74.5)).norm(), kCentrePx);
  // Lights turned by the estimated angles agree with the simulator's object-frame lights.
  const Capture registered = RegisteredCapture(capture, r, dir / "out");
  const std::vector<LpEntry> truth = ReadLp(dir / "sim" / "truth" / "lights_object.lp");
  for (size_t i = 0; i < truth.size(); ++i) {
    ASSERT_TRUE(registered.images[i].light_in_object);
    const double deg = std::acos(std::min(1.0, registered.images[i].light_in_object->dot(truth[i].direction))) *
                       180 / std::numbers::pi;
    EXPECT_LT(deg, 0.05) << i;  // An angle error of 0.05 degrees is 0.1 px at 120 px radius.
  }
}

TEST(Scenes, BlackAndTexturelessImagesFailAndTheOthersRegister) {
  test::RegisterTempDir dir;
  const fs::path cap_path = SmallScene(dir);
  const cv::Mat like = cv::imread((dir / "sim/images/img_005.png").string());
  cv::imwrite((dir / "sim/images/img_005.png").string(), cv::Mat::zeros(like.size(), like.type()));
  cv::imwrite((dir / "sim/images/img_009.png").string(), cv::Mat(like.size(), like.type(), cv::Scalar::all(128)));
  const RegisterResult r = RegisterImages(ReadCapture(cap_path), Quiet());
  EXPECT_EQ(r.images[5].status, RegisterStatus::kFailed);
  EXPECT_NE(r.images[5].reason.find("black"), std::string::npos) << r.images[5].reason;
  EXPECT_EQ(r.images[9].status, RegisterStatus::kFailed);
  EXPECT_NE(r.images[9].reason.find("textureless"), std::string::npos) << r.images[9].reason;
  EXPECT_EQ(r.summary.ok, 14) << test::NotOk(r);
  EXPECT_LT(test::CornerErrors(r, test::ReadTruth(dir / "sim")).max_px, kSmallSceneWorstPx);
  // Left out of the registered capture, which still has the 14 others.
  EXPECT_EQ(RegisteredCapture(ReadCapture(cap_path), r, dir / "out").images.size(), 14u);
}

TEST(Scenes, ABlackReferenceIsAnInputErrorNamingIt) {
  test::RegisterTempDir dir;
  const fs::path cap_path = SmallScene(dir);
  const cv::Mat like = cv::imread((dir / "sim/images/img_000.png").string());
  cv::imwrite((dir / "sim/images/img_000.png").string(), cv::Mat::zeros(like.size(), like.type()));
  try {
    RegisterImages(ReadCapture(cap_path), Quiet());
    FAIL() << "registered onto a black reference";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("img_000.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--reference"), std::string::npos) << e.what();
  }
}

TEST(Scenes, HalfTurnsFromFeaturesAlone) {
  test::RegisterTempDir dir;
  const fs::path cap_path = test::SimulateScene(
      dir.path(), test::TurntableScene(160, 160, 12, R"("angles_deg": [0, 30, 60, 90, 120, 150, 180, -150, -120, -90, -60, -30])", 78));
  Capture capture = ReadCapture(cap_path);
  for (CaptureImage& im : capture.images) im.turntable_deg.reset();  // No nominal angles.
  const RegisterResult r = RegisterImages(capture, Quiet());
  EXPECT_EQ(r.summary.failed, 0);
  for (const ImageRegistration& im : r.images)
    EXPECT_NE(im.status, RegisterStatus::kFailed) << im.path.filename() << ": " << im.reason;
  const test::CornerStats e = test::CornerErrors(r, test::ReadTruth(dir / "sim"));
  EXPECT_LT(e.max_px, kHalfTurnWorstPx) << "mean " << e.mean_px;
}

TEST(Scenes, AStaticTexturedBackgroundDoesNotPullTheEstimate) {
  test::RegisterTempDir dir;
  const fs::path cap_path = SmallScene(dir);
  // Paint the same bright, textured pattern outside the turning disc of every image.
  cv::Mat pattern(150, 200, CV_8UC3);
  cv::RNG rng(11);
  rng.fill(pattern, cv::RNG::UNIFORM, 40, 220);
  cv::GaussianBlur(pattern, pattern, cv::Size(0, 0), 1.5);
  cv::Mat outside(150, 200, CV_8U, cv::Scalar(255));
  cv::circle(outside, cv::Point(100, 75), 74, 0, -1);
  const Capture capture = ReadCapture(cap_path);
  for (const CaptureImage& im : capture.images) {
    cv::Mat img = cv::imread(im.path.string());
    pattern.copyTo(img, outside);
    cv::imwrite(im.path.string(), img);
  }
  const RegisterResult r = RegisterImages(capture, Quiet());
  EXPECT_EQ(r.summary.failed, 0);
  const test::CornerStats e = test::CornerErrors(r, test::ReadTruth(dir / "sim"));
  EXPECT_LT(e.mean_px, kSmallSceneMeanPx);
  EXPECT_LT(e.max_px, kSmallSceneWorstPx);
}

TEST(Scenes, ImagesOfDifferentSizesAreAnErrorNamingBoth) {
  test::RegisterTempDir dir;
  const fs::path cap_path = SmallScene(dir);
  const cv::Mat img = cv::imread((dir / "sim/images/img_003.png").string());
  cv::Mat smaller;
  cv::resize(img, smaller, cv::Size(180, 150));
  cv::imwrite((dir / "sim/images/img_003.png").string(), smaller);
  try {
    RegisterImages(ReadCapture(cap_path), Quiet());
    FAIL() << "registered images of different sizes";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("img_003.png"), std::string::npos) << m;
    EXPECT_NE(m.find("img_000.png"), std::string::npos) << m;
    EXPECT_NE(m.find("180x150"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace ptm
