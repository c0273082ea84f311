// Periodic textures for hard registration cases: the albedo checker (its period, its flips, its
// rotation and bounds) and the sinusoidal grating relief (its closed form and its normals), and
// the reader's errors for their keys.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "capture/base/error.h"
#include "capture/sim/scene.h"
#include "capture/sim/surface.h"
#include "tests/capture/sim/simulate_helpers.h"

namespace ptm {
namespace {
using namespace sim_test;

const char* kOverhead = R"({"type": "list", "directions": [[0, 0, 1]]})";
const Eigen::Vector3d kColor(0.8, 0.6, 0.4), kColor2(0.2, 0.3, 0.1);

// The truth albedo of a 64x48 scene whose only region is `checker` (a JSON object's inside).
cv::Mat CheckerAlbedo(const TempDir& dir, const std::string& checker) {
  RunScene(dir, Scene(kOverhead, R"("albedo": {"color": [0.5, 0.5, 0.5], "regions": [{"shape":
      "checker", "color": [0.8, 0.6, 0.4], "color2": [0.2, 0.3, 0.1], )" +
                                     checker + "}]}"));
  return ReadRgb(dir / "out/truth/albedo.png");
}

// The 16-bit truth albedo rounds each value; a comparison of two of them (or of one against
// color + color2 - another) carries two roundings, plus the float arithmetic of the blend.
constexpr double kTwoRoundings = 2 * kHalf16 + kFloat;

double MaxDiff(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).cwiseAbs().maxCoeff();  // Per channel, as the tolerances are.
}

TEST(TextureEffects, CheckerRepeatsEveryTwoCellsAndFlipsEveryCell) {
  TempDir dir;
  const cv::Mat albedo = CheckerAlbedo(dir, R"("cell_px": 8)");
  // Integer cells from the image's top-left edge: pixel centres sit half a pixel or more from
  // every cell edge, so every pixel is one colour or the other, never a blend.
  for (int r = 0; r < albedo.rows; ++r) {
    for (int c = 0; c < albedo.cols; ++c) {
      const bool first = (r / 8 + c / 8) % 2 == 0;
      EXPECT_LT(MaxDiff(At(albedo, r, c), (first ? kColor : kColor2)), kTwoRoundings)
          << r << " " << c;
      if (c + 16 < albedo.cols) {
        EXPECT_LT(MaxDiff(At(albedo, r, c + 16), At(albedo, r, c)), kTwoRoundings);
      }
    }
  }
  EXPECT_LT(MaxDiff(At(albedo, 0, 0), kColor), kTwoRoundings);  // The grid's origin cell.
  EXPECT_LT(MaxDiff(At(albedo, 0, 8), kColor2), kTwoRoundings);
  EXPECT_LT(MaxDiff(At(albedo, 8, 0), kColor2), kTwoRoundings);
}

TEST(TextureEffects, RotatedCheckerKeepsItsPeriodAlongItsOwnAxes) {
  TempDir dir;
  // At 45 degrees with cells of 8 sqrt(2) px, one cell along the grid's u axis is the image step
  // (+8 columns, -8 rows) and one along v is (+8, +8): each flips the colour, and (+16, 0), one
  // cell along both, keeps it. This holds for blended edge pixels too, since the steps keep
  // their distances to the cell edges: a flip maps value x to color + color2 - x.
  const cv::Mat albedo = CheckerAlbedo(dir, R"("cell_px": 11.313708498984761, "angle_deg": 45)");
  const Eigen::Vector3d sum = kColor + kColor2;
  int blended = 0;
  for (int r = 8; r + 8 < albedo.rows; ++r) {
    for (int c = 0; c + 16 < albedo.cols; ++c) {
      const Eigen::Vector3d x = At(albedo, r, c);
      EXPECT_LT(MaxDiff(At(albedo, r - 8, c + 8), (sum - x)), kTwoRoundings) << r << " " << c;
      EXPECT_LT(MaxDiff(At(albedo, r + 8, c + 8), (sum - x)), kTwoRoundings) << r << " " << c;
      EXPECT_LT(MaxDiff(At(albedo, r, c + 16), x), kTwoRoundings) << r << " " << c;
      blended += (x - kColor).norm() > 0.01 && (x - kColor2).norm() > 0.01;
    }
  }
  EXPECT_GT(blended, 0);  // Diagonal edges cross pixels: the soft edge shows.
}

TEST(TextureEffects, BoundedCheckerStartsAtItsMinCornerAndStaysInside) {
  TempDir dir;
  const cv::Mat albedo =
      CheckerAlbedo(dir, R"("cell_px": 4, "min_px": [10, 6], "max_px": [29, 21])");
  const Eigen::Vector3d base(0.5, 0.5, 0.5);
  EXPECT_LT(MaxDiff(At(albedo, 6, 10), kColor), kTwoRoundings);  // The grid starts here...
  EXPECT_LT(MaxDiff(At(albedo, 6, 14), kColor2), kTwoRoundings);
  EXPECT_LT(MaxDiff(At(albedo, 21, 29), kColor2), kTwoRoundings);  // ...(cell 3 + 4: odd)
  EXPECT_LT(MaxDiff(At(albedo, 5, 10), base), kTwoRoundings);      // ...and ends at the bounds.
  EXPECT_LT(MaxDiff(At(albedo, 6, 9), base), kTwoRoundings);
  EXPECT_LT(MaxDiff(At(albedo, 22, 29), base), kTwoRoundings);
  EXPECT_LT(MaxDiff(At(albedo, 21, 30), base), kTwoRoundings);
  EXPECT_LT(MaxDiff(At(albedo, 40, 50), base), kTwoRoundings);
}

// The object maps of a 64x48 scene with the given surface (the height map is not a truth file).
sim::ObjectMaps SurfaceMaps(const std::string& surface) {
  return sim::BuildObjectMaps(sim::ParseScene(Scene(kOverhead, surface), "grating.json"));
}

TEST(TextureEffects, GratingIsItsSinusoidWithItsPeriodAndExactNormals) {
  constexpr double kPeriod = 12, kHeight = 0.8, kAngleDeg = 30, kPhaseDeg = 45;
  const sim::ObjectMaps maps = SurfaceMaps(
      R"("surface": {"features": [{"type": "grating", "period_px": 12, "height_px": 0.8,
         "angle_deg": 30, "phase_deg": 45}]})");
  const double cx = 31.5, cy = 23.5, k = 2 * std::numbers::pi / kPeriod;
  const double a = kAngleDeg * std::numbers::pi / 180, phase = kPhaseDeg * std::numbers::pi / 180;
  // Heights and normals are stored as floats: a few ulps of values of order 1.
  constexpr double kStored = 1e-6;
  for (int r = 0; r < maps.height.rows; ++r) {
    for (int c = 0; c < maps.height.cols; ++c) {
      // Offsets from the image centre with y up; d = (cos a, sin a).
      const double along = (c - cx) * std::cos(a) + (cy - r) * std::sin(a);
      const double arg = k * along + phase;
      ASSERT_NEAR(maps.height.at<float>(r, c), kHeight * std::sin(arg), kStored) << r << " " << c;
      // dh/dx and dh/dy (y up) are the slope along d times d: n = normalize(-slope d, 1).
      const double slope = kHeight * k * std::cos(arg);
      const Eigen::Vector3d n =
          Eigen::Vector3d(-slope * std::cos(a), -slope * std::sin(a), 1).normalized();
      const cv::Vec3f got = maps.normal.at<cv::Vec3f>(r, c);
      ASSERT_LT((Eigen::Vector3d(got[0], got[1], got[2]) - n).norm(), kStored) << r << " " << c;
    }
  }
}

TEST(TextureEffects, AxisGratingRepeatsAlongItsDirectionAndIsConstantAcrossIt) {
  // angle 90: the wave runs up the image, so every row is constant and rows repeat every period.
  const sim::ObjectMaps maps = SurfaceMaps(
      R"("surface": {"features": [{"type": "grating", "period_px": 10, "height_px": 1,
         "angle_deg": 90}]})");
  // The sinusoid evaluated at arguments 2 pi apart in double, stored as float.
  constexpr double kStored = 1e-6;
  for (int r = 0; r + 10 < maps.height.rows; ++r) {
    for (int c = 0; c < maps.height.cols; ++c) {
      EXPECT_NEAR(maps.height.at<float>(r, c), maps.height.at<float>(r, 0), kStored);
      EXPECT_NEAR(maps.height.at<float>(r + 10, c), maps.height.at<float>(r, c), kStored);
      EXPECT_NEAR(maps.height.at<float>(r + 5, c), -maps.height.at<float>(r, c), kStored);
      EXPECT_NEAR(maps.normal.at<cv::Vec3f>(r, c)[0], 0, kStored);  // No tilt across the wave.
    }
  }
  double lo, hi;
  cv::minMaxLoc(maps.height, &lo, &hi);
  EXPECT_GT(hi, 0.95);  // Rows sample the peak to within cos(2 pi 0.5 / 10) = 0.95 of it.
  EXPECT_LT(lo, -0.95);
}

void ExpectSceneError(const std::string& extra, const std::string& needle) {
  ExpectSceneTextError(Scene(kOverhead, extra), needle);
}

TEST(TextureEffects, BadCheckerAndGratingKeysThrowNamingTheKey) {
  auto checker = [](const std::string& keys) {
    return R"("albedo": {"regions": [{"shape": "checker", "color": [1, 1, 1], )" + keys + "}]}";
  };
  ExpectSceneError(checker(R"("cell_px": 8)"), "albedo.regions[0].color2");
  ExpectSceneError(checker(R"("color2": [0, 0, 0])"), "albedo.regions[0].cell_px");
  ExpectSceneError(checker(R"("cell_px": 0.5, "color2": [0, 0, 0])"), "albedo.regions[0].cell_px");
  ExpectSceneError(checker(R"("cell_px": 8, "color2": [0, 0, 0], "min_px": [1, 1])"),
                   "albedo.regions[0].max_px");
  ExpectSceneError(checker(R"("cell_px": 8, "color2": [0, 0, 0], "radius_px": 3)"), "radius_px");
  ExpectSceneError(checker(R"("cell_px": 8, "color2": [0, 0, 2])"), "albedo.regions[0].color2");
  ExpectSceneError(
      R"("albedo": {"regions": [{"shape": "disc", "center_px": [3, 3], "radius_px": 2,
          "color": [1, 1, 1], "color2": [0, 0, 0]}]})",
      "color2");
  auto grating = [](const std::string& keys) {
    return R"("surface": {"features": [{"type": "grating", )" + keys + "}]}";
  };
  ExpectSceneError(grating(R"("period_px": 1, "height_px": 1)"), "surface.features[0].period_px");
  ExpectSceneError(grating(R"("height_px": 1)"), "surface.features[0].period_px");
  ExpectSceneError(grating(R"("period_px": 20)"), "surface.features[0].height_px");
  ExpectSceneError(grating(R"("period_px": 20, "height_px": 1, "phase_deg": 400)"),
                   "surface.features[0].phase_deg");
  ExpectSceneError(grating(R"("period_px": 20, "height_px": 1, "sigma_px": 2)"), "sigma_px");
}

}  // namespace
}  // namespace ptm
