// A lamp at a finite distance ("near_lamp") and a flash whose power varies ("flash"): the closed
// form on a flat plane, the distant limit, the power scaling and its spread, the highlight of an
// off-centre ball, the held-out images (distant, power 1) and the keys' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/capture/sim/simulate_helpers.h"

namespace ptm {
namespace {
using namespace sim_test;

// The near lamp's shading runs in single precision from double directions: a few float steps.
constexpr double kNearTolerance = 1e-5;
// Distant limit: at 1e6 px the falloff differs from 1 by about 2 |x| / D, under 1e-4 for the
// 64 x 48 scene (|x| <= 40 px).
constexpr double kFarTolerance = 1e-4;
// The flash multiplies floats: one rounding of the product, relative.
constexpr double kPowerTolerance = 1e-6;

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

double MaxDifference(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

// A flat matte plane of albedo 0.5 (65 x 49: the centre point is pixel (32, 24)) lit from
// overhead: the centre sees the lamp straight above at distance D, so it matches the distant
// render; a corner pixel at x from the centre sees cos = D / r and falloff (D / r)^2, r = |P - x|.
TEST(NearLamp, FlatPlaneFollowsTheClosedForm) {
  TempDir dir;
  const char* lights = R"({"type": "list", "directions": [[0, 0, 1]]})";
  const std::string base = R"("albedo": {"color": [0.5, 0.5, 0.5]}, "output": {"format": "exr"})";
  const double d = 100;
  RunScene(dir, Scene(lights, base, 65, 49), "distant");
  const SimulateSummary near =
      RunScene(dir, Scene(lights, base + R"(, "near_lamp": {"distance_px": 100})", 65, 49), "near");
  EXPECT_EQ(near.effects, "lambert,near_lamp,exr");
  const cv::Mat far_image = ReadRgb(dir / "distant/images/img_000.exr");
  const cv::Mat near_image = ReadRgb(dir / "near/images/img_000.exr");
  EXPECT_NEAR(At(near_image, 24, 32).x(), At(far_image, 24, 32).x(), kFloat);
  EXPECT_NEAR(At(near_image, 24, 32).x(), 0.5, kFloat);
  for (const auto& [row, col] : {std::pair{0, 0}, std::pair{48, 64}, std::pair{24, 0}}) {
    const double dx = col - 32, dy = 24 - row, r = std::sqrt(dx * dx + dy * dy + d * d);
    const double expected = 0.5 * (d / r) * (d / r) * (d / r);  // cos x falloff.
    EXPECT_NEAR(At(near_image, row, col).x(), expected, kNearTolerance) << row << ", " << col;
    EXPECT_LT(At(near_image, row, col).x(), At(far_image, row, col).x() - 0.01);
  }
  // The truth lists the lamp at D l from the centre point, power 1 (no flash).
  const nlohmann::json truth = ReadJson(dir / "near/truth/lamps.json");
  EXPECT_EQ(truth["format"], "ptmkit-lamps-truth");
  EXPECT_EQ(truth["center_px"], nlohmann::json({32.0, 24.0}));
  ASSERT_EQ(truth["images"].size(), 1u);
  EXPECT_EQ(truth["images"][0]["name"], "img_000.exr");
  EXPECT_EQ(truth["images"][0]["position_px"], nlohmann::json({0.0, 0.0, 100.0}));
  EXPECT_EQ(truth["images"][0]["power"], 1.0);
  EXPECT_FALSE(fs::exists(dir / "distant/truth/lamps.json"));
}

// A lamp a million pixels away is the distant light: relief, shadows, specular, a ball, and the
// turntable (whose lamp stays in the camera frame while the object turns).
TEST(NearLamp, FarLampMatchesTheDistantRender) {
  const char* lights =
      R"({"type": "list", "directions": [[0.5, 0.3, 0.8124038], [-0.4, -0.6, 0.6928203]]})";
  const std::string object =
      R"("surface": {"features": [{"type": "bump", "center_px": [30, 20], "sigma_px": 6,
           "height_px": 5}]}, "shadows": true, "specular": {"strength": 0.3, "exponent": 20},
         "spheres": [{"center_px": [50, 36], "radius_px": 8, "albedo": [0.1, 0.1, 0.1]}],
         "output": {"format": "exr"})";
  for (const std::string& extra :
       {std::string(), std::string(R"(, "turntable": {"max_deg": 20})")}) {
    TempDir dir;
    RunScene(dir, Scene(lights, object + extra), "distant");
    RunScene(dir, Scene(lights, object + extra + R"(, "near_lamp": {"distance_px": 1e6})"), "near");
    for (const char* name : {"img_000.exr", "img_001.exr"}) {
      const cv::Mat a = ReadRgb(dir / "distant/images" / name);
      const cv::Mat b = ReadRgb(dir / "near/images" / name);
      EXPECT_LT(MaxDifference(a, b), kFarTolerance) << name << extra;
      EXPECT_GT(MaxDifference(a, b), 0) << "the near lamp did not run: " << name << extra;
    }
  }
}

// Shows the ball's highlight: where it is brightest, as (column, row), sub-pixel by centroid of
// the pixels within 80% of the peak.
cv::Point2d Highlight(const cv::Mat& rgb, double cx, double cy, double radius) {
  double peak = 0;
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c)
      if (std::hypot(c - cx, r - cy) < radius - 1) peak = std::max(peak, At(rgb, r, c).x());
  double sw = 0, sx = 0, sy = 0;
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c) {
      const double v = At(rgb, r, c).x();
      if (std::hypot(c - cx, r - cy) < radius - 1 && v > 0.8 * peak)
        sw += v, sx += v * c, sy += v * r;
    }
  return {sx / sw, sy / sw};
}

// A ball far left of the centre under an overhead lamp 100 px up: the lamp lies up and to its
// right, so the highlight leaves the ball's centre (where the distant overhead light puts it)
// for the point of the ball that mirrors the lamp.
TEST(NearLamp, OffCentreBallsHighlightMovesTowardTheLamp) {
  TempDir dir;
  const char* lights = R"({"type": "list", "directions": [[0, 0, 1]]})";
  const std::string base =
      R"("albedo": {"color": [0.02, 0.02, 0.02]}, "output": {"format": "exr"},
         "spheres": [{"center_px": [25, 40], "radius_px": 20}])";
  RunScene(dir, Scene(lights, base, 161, 81), "distant");
  RunScene(dir, Scene(lights, base + R"(, "near_lamp": {"distance_px": 100})", 161, 81), "near");
  const cv::Point2d distant = Highlight(ReadRgb(dir / "distant/images/img_000.exr"), 25, 40, 20);
  const cv::Point2d near = Highlight(ReadRgb(dir / "near/images/img_000.exr"), 25, 40, 20);
  EXPECT_NEAR(distant.x, 25, 0.3);
  EXPECT_NEAR(distant.y, 40, 0.3);
  // The ball's centre is 55 px left of the centre point (80, 40), the lamp at (0, 0, 100) from
  // it. The highlight is where the ball's point r n reflects the lamp: n is the half vector of
  // the view and the direction from that point toward the lamp (a fixed point, a few steps).
  const Eigen::Vector3d centre(-55, 0, 0), lamp(0, 0, 100);
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  for (int i = 0; i < 50; ++i)
    n = ((lamp - centre - 20 * n).normalized() + Eigen::Vector3d::UnitZ()).normalized();
  EXPECT_GT(near.x, distant.x + 3);  // Moved right, toward the lamp.
  EXPECT_NEAR(near.x, 25 + 20 * n.x(), 0.5);
  EXPECT_NEAR(near.y, 40, 0.3);
}

// The flash multiplies each image's whole signal (object and ball) by the power in the truth.
TEST(Flash, ImagesScaleByTheTruthsPower) {
  TempDir dir;
  const char* lights = R"({"type": "spiral", "count": 6})";
  const std::string base =
      R"("surface": {"features": [{"type": "bump", "center_px": [30, 20], "sigma_px": 6,
           "height_px": 5}]}, "shadows": true,
         "spheres": [{"center_px": [50, 36], "radius_px": 8}], "output": {"format": "exr"})";
  RunScene(dir, Scene(lights, base), "steady");
  const SimulateSummary flash =
      RunScene(dir, Scene(lights, base + R"(, "flash": {"power_sigma": 0.3})"), "flash");
  EXPECT_EQ(flash.effects, "lambert,shadows,sphere,flash,exr");
  const nlohmann::json truth = ReadJson(dir / "flash/truth/lamps.json");
  EXPECT_EQ(truth["power_sigma"], 0.3);
  ASSERT_EQ(truth["images"].size(), 6u);
  int off = 0;
  for (int i = 0; i < 6; ++i) {
    const nlohmann::json& image = truth["images"][i];
    EXPECT_FALSE(image.contains("position_px"));  // No near lamp.
    const double p = image["power"];
    off += std::abs(p - 1) > 0.01;
    const std::string name = image["name"];
    const cv::Mat a = ReadRgb(dir / "steady/images" / name);
    const cv::Mat b = ReadRgb(dir / "flash/images" / name);
    EXPECT_LT(MaxDifference(a * p, b), kPowerTolerance * p) << name;
  }
  EXPECT_GE(off, 4);  // Sigma 0.3: nearly every power is well away from 1.
}

std::vector<double> Powers(const fs::path& truth) {
  std::vector<double> powers;
  const nlohmann::json j = ReadJson(truth);
  for (const nlohmann::json& image : j["images"]) powers.push_back(image["power"]);
  return powers;
}

// Reproducible for a seed, different for another, and spread as asked over 200 images.
TEST(Flash, PowersAreReproducibleWithTheRequestedSpread) {
  TempDir dir;
  const char* lights = R"({"type": "spiral", "count": 200})";
  const std::string flash = R"("flash": {"power_sigma": 0.1}, "output": {"format": "exr"})";
  RunScene(dir, Scene(lights, R"("seed": 3, )" + flash, 8, 8), "a");
  RunScene(dir, Scene(lights, R"("seed": 3, )" + flash, 8, 8), "b");
  RunScene(dir, Scene(lights, R"("seed": 4, )" + flash, 8, 8), "c");
  const std::vector<double> a = Powers(dir / "a/truth/lamps.json");
  ASSERT_EQ(a.size(), 200u);
  EXPECT_EQ(a, Powers(dir / "b/truth/lamps.json"));
  EXPECT_NE(a, Powers(dir / "c/truth/lamps.json"));
  double sum = 0, sum2 = 0;
  for (double p : a) {
    EXPECT_GT(p, 0);
    sum += p, sum2 += p * p;
  }
  const double mean = sum / a.size(),
               sd = std::sqrt((sum2 - a.size() * mean * mean) / (a.size() - 1));
  EXPECT_NEAR(mean, 1, 0.05);  // Mean 1 by construction; its standard error is 0.007.
  EXPECT_NEAR(sd, 0.1, 0.03);  // Within 30% of sigma.
}

// Held-out images are the relighting truth: distant lights at power 1, whatever the capture's
// lamp and flash.
TEST(NearLamp, HeldoutImagesStayDistantAtPowerOne) {
  TempDir dir;
  const std::string base =
      R"("heldout_lights": {"type": "spiral", "count": 3, "azimuth_offset_deg": 20},
         "surface": {"features": [{"type": "bump", "center_px": [30, 20], "sigma_px": 6,
           "height_px": 5}]}, "output": {"format": "exr"})";
  const char* lights = R"({"type": "spiral", "count": 4})";
  RunScene(dir, Scene(lights, base), "plain");
  RunScene(dir, Scene(lights, base + R"(, "near_lamp": {"distance_px": 80},
                                        "flash": {"power_sigma": 0.2})"),
           "lamp");
  for (const char* name : {"held_000.exr", "held_001.exr", "held_002.exr"})
    EXPECT_EQ(MaxDifference(ReadRgb(dir / "plain/truth/heldout" / name),
                            ReadRgb(dir / "lamp/truth/heldout" / name)),
              0)
        << name;
  EXPECT_GT(MaxDifference(ReadRgb(dir / "plain/images/img_000.exr"),
                          ReadRgb(dir / "lamp/images/img_000.exr")),
            0.01);
  EXPECT_EQ(ReadJson(dir / "lamp/truth/lamps.json")["images"].size(), 4u);
}

// samples/near_lamp.json: 40 images with a lamp 800 px from the centre, 16 held-out.
TEST(NearLamp, TheSampleSceneSimulates) {
  TempDir dir;
  SimulateOptions options;
  options.quiet = true;
  const SimulateSummary summary =
      Simulate(fs::path(PTM_SOURCE_DIR) / "samples/near_lamp.json", dir / "out", options);
  EXPECT_EQ(summary.images, 40);
  EXPECT_EQ(summary.heldout, 16);
  EXPECT_EQ(summary.effects, "lambert,sphere,near_lamp,flash,noise,png8");
  const nlohmann::json truth = ReadJson(dir / "out/truth/lamps.json");
  ASSERT_EQ(truth["images"].size(), 40u);
  for (const nlohmann::json& image : truth["images"]) {
    const std::vector<double> p = image["position_px"];
    EXPECT_NEAR(std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), 800, 1e-9);
    EXPECT_GT(p[2], 0);
  }
}

TEST(NearLamp, BadKeysAreNamed) {
  const char* lights = R"({"type": "spiral", "count": 2})";
  ExpectSceneTextError(Scene(lights, R"("near_lamp": {"distance_px": -5})"),
                       "near_lamp.distance_px");
  ExpectSceneTextError(Scene(lights, R"("near_lamp": {"distance_px": 0})"),
                       "near_lamp.distance_px");
  ExpectSceneTextError(Scene(lights, R"("near_lamp": {})"), "near_lamp.distance_px");
  ExpectSceneTextError(Scene(lights, R"("near_lamp": {"distance_px": 100, "height_px": 3})"),
                       "'height_px' in near_lamp");
  ExpectSceneTextError(Scene(lights, R"("near_lamp": 800)"), "near_lamp");
  ExpectSceneTextError(Scene(lights, R"("flash": {"power_sigma": -0.1})"), "flash.power_sigma");
  ExpectSceneTextError(Scene(lights, R"("flash": {"sigma": 0.1})"), "'sigma' in flash");
  ExpectSceneTextError(Scene(lights, R"("near_lamps": {"distance_px": 100})"), "'near_lamps'");
}

}  // namespace
}  // namespace ptm
