// `ptm lights` on a real chrome ball (../shared/data/real-captures/chrome-ball, issue 23):
// twelve 8-bit sRGB photographs of 512x340, a faint rim, flare and a stand; the ball fills 239
// px of the frame's 340. Its `reference_lights.txt` is itself a measurement, good to about 3
// degrees (a plain highlight centroid on the mask's circle reproduces it to 3 mean, 8.5
// worst), so the lights are held to the targets against it: within 3.5 degrees mean
// and 9.5 worst, with the mask's circle as a hint and with none. Skipped when the folder is
// absent (it is never copied into the project).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>

#include "capture/codecs/image_io.h"
#include "capture/manifest.h"
#include "lights/lights.h"
#include "tests/lights/lights_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

constexpr int kImages = 12;
// The targets against the reference (its own error is about 3 deg mean, 8.5 worst).
constexpr double kMaxMeanDeg = 3.5, kMaxWorstDeg = 9.5;
// Without a hint: the circle within 3 px of the mask's centre and 3% of its radius.
constexpr double kMaxCentrePx = 3, kMaxRadiusFraction = 0.03;

fs::path Folder() { return fs::path(PTM_SHARED_DIR) / "data" / "real-captures" / "chrome-ball"; }

// The authors' mask as a circle: the centroid of its pixels and the radius of a disc of their
// area (253.27, 147.77, 119.49).
Eigen::Vector3d MaskCircle() {
  const cv::Mat mask = ReadImage(Folder() / "mask.png");
  const double half = FullScale(mask.depth()) / 2;
  cv::Mat grey;
  mask.convertTo(grey, CV_64F);
  if (grey.channels() > 1) cv::extractChannel(grey, grey, 0);
  double n = 0, sx = 0, sy = 0;
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x)
      if (grey.at<double>(y, x) > half) n += 1, sx += x, sy += y;
  return {sx / n, sy / n, std::sqrt(n / std::numbers::pi)};
}

std::vector<Eigen::Vector3d> ReferenceLights() {
  std::ifstream in(Folder() / "reference_lights.txt");
  std::vector<Eigen::Vector3d> lights;
  double x, y, z;
  while (in >> x >> y >> z) lights.emplace_back(x, y, z);
  return lights;
}

Capture ChromeCapture() {
  Capture c;
  for (int i = 0; i < kImages; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%02d.png", i);
    c.images.emplace_back().path = Folder() / name;
  }
  return c;
}

// Every image ok and the lights within the targets of the reference.
void CheckLights(const LightsResult& r, const std::string& what) {
  const std::vector<Eigen::Vector3d> reference = ReferenceLights();
  ASSERT_EQ(reference.size(), static_cast<size_t>(kImages));
  ASSERT_EQ(r.images.size(), static_cast<size_t>(kImages));
  EXPECT_EQ(r.summary.ok, kImages) << what;
  double sum = 0, worst = 0;
  for (int i = 0; i < kImages; ++i) {
    const ImageLight& im = r.images[static_cast<size_t>(i)];
    EXPECT_EQ(im.status, LightStatus::kOk) << what << ": " << im.path << ": " << im.reason;
    EXPECT_TRUE(std::isfinite(im.uncertainty_deg) && im.uncertainty_deg > 0) << im.path;
    const double e = test::AngleDeg(im.light_in_camera, reference[static_cast<size_t>(i)]);
    sum += e, worst = std::max(worst, e);
  }
  EXPECT_LE(sum / kImages, kMaxMeanDeg) << what;
  EXPECT_LE(worst, kMaxWorstDeg) << what;
}

// The mask's circle as a hint, with the default tolerance: every image ok (before issue 23
// all were suspect, "its rim shows on only 15% of its outline", and the run wrote nothing).
TEST(LightsRealChrome, TheMasksCircleAsAHintGivesEveryLight) {
  if (!fs::exists(Folder() / "reference_lights.txt")) GTEST_SKIP() << Folder() << " is absent";
  LightsOptions o;
  o.quiet = true;
  o.spheres = {MaskCircle()};
  const LightsResult r = FindLights(ChromeCapture(), o);
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_FALSE(r.spheres[0].suspect) << r.spheres[0].reason;
  CheckLights(r, "hint");
}

// No hint: detection finds the ball from the twelve images together, its circle close to the
// mask's (before issue 23: an 83 px circle inside the ball, its lights 43 degrees off).
TEST(LightsRealChrome, FoundWithoutAHint) {
  if (!fs::exists(Folder() / "reference_lights.txt")) GTEST_SKIP() << Folder() << " is absent";
  LightsOptions o;
  o.quiet = true;
  o.detect = true;
  const LightsResult r = FindLights(ChromeCapture(), o);
  ASSERT_EQ(r.spheres.size(), 1u);
  const SphereFit& s = r.spheres[0];
  EXPECT_FALSE(s.suspect) << s.reason;
  const Eigen::Vector3d mask = MaskCircle();
  EXPECT_LE((s.geom.head<2>() - mask.head<2>()).norm(), kMaxCentrePx)
      << s.geom.transpose() << " against the mask's " << mask.transpose();
  EXPECT_LE(std::abs(s.geom.z() - mask.z()), kMaxRadiusFraction * mask.z()) << s.geom.z();
  CheckLights(r, "no hint");
}

}  // namespace
}  // namespace ptm
