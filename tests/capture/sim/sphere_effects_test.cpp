// The reference spheres' looks that make them like real photographs: chrome balls reflecting an
// environment (window, floor, dim room), dark backdrops with a faint rim and a table edge, stands,
// balls cut by the image border, hint-less spheres, bloom and star flare around what clips, and
// the lens' blur.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "capture/base/error.h"
#include "capture/manifest.h"
#include "tests/capture/sim/simulate_helpers.h"

namespace ptm {
namespace {
using namespace sim_test;

// A 96x72 scene: a ball of radius 30 at (48, 36), room enough for its rim, backdrop and stand.
constexpr double kCx = 48, kCy = 36, kRadius = 30;
const char* kTwoLights =
    R"({"type": "list", "directions": [[0.5, 0.3, 0.8124038], [-0.4, 0.2, 0.8944272]]})";

std::string Ball(const std::string& extra) {
  return R"({"center_px": [48, 36], "radius_px": 30)" + (extra.empty() ? "" : ", " + extra) + "}";
}

std::string BigScene(const std::string& lights, const std::string& extra) {
  return Scene(lights, R"("albedo": {"color": [0.1, 0.1, 0.1]}, )" + extra, 96, 72);
}

// Where the ball shows direction d by mirror reflection (and where the lamp at d shows): the
// normal is the half vector of d and the view, at centre + radius (n_x, -n_y) in pixels.
cv::Point2d MirrorPixel(const Eigen::Vector3d& d) {
  const Eigen::Vector3d n = (d.normalized() + Eigen::Vector3d::UnitZ()).normalized();
  return {kCx + kRadius * n.x(), kCy - kRadius * n.y()};
}

double Grey(const cv::Mat& rgb, int row, int col) {
  const cv::Vec3f v = rgb.at<cv::Vec3f>(row, col);
  return (v[0] + v[1] + v[2]) / 3;
}

const char* kWindowRoom =
    R"("environment": {"room_color": [0.02, 0.02, 0.02], "room_gradient": 0.5,
         "windows": [{"direction": [-0.5, 0.5, 0.7071068], "width_deg": 20, "height_deg": 20,
                      "radiance": [0.9, 0.6, 0.3]}],
         "floor": {"elevation_deg": -20, "color": [0.1, 0.1, 0.1]}})";

TEST(SphereEffects, ChromeReflectsTheWindowAndFloorTheSameInEveryImage) {
  TempDir dir;
  const SimulateSummary summary = RunScene(
      dir, BigScene(kTwoLights, R"("spheres": [)" + Ball(R"("material": "chrome")") + "], " +
                                    kWindowRoom + R"(, "output": {"format": "exr"})"));
  EXPECT_EQ(summary.effects, "lambert,sphere,chrome,environment,exr");
  const cv::Mat a = ReadRgb(dir / "out/images/img_000.exr");
  const cv::Mat b = ReadRgb(dir / "out/images/img_001.exr");
  // The window's centre mirrors to this pixel; the window spans +-10 degrees, about +-2.5 px of
  // the ball there, so the whole pixel sees it: reflectance 0.8 x its radiance.
  const cv::Point2d w = MirrorPixel({-0.5, 0.5, 0.7071068});
  const int wr = static_cast<int>(std::lround(w.y)), wc = static_cast<int>(std::lround(w.x));
  for (const cv::Mat* image : {&a, &b}) {
    EXPECT_NEAR(At(*image, wr, wc).x(), 0.8 * 0.9, kFloat);
    EXPECT_NEAR(At(*image, wr, wc).z(), 0.8 * 0.3, kFloat);
  }
  // The floor (reflected y below sin(-20 deg)) low on the ball is brighter than the room just
  // below the centre (reflected y about -0.2, above the floor's edge).
  EXPECT_NEAR(At(a, 56, 48).x(), 0.8 * 0.1, kFloat);
  const double room = At(a, 39, 48).x();
  EXPECT_GT(room, 0.8 * 0.02 * 0.5);
  EXPECT_LT(room, 0.8 * 0.02 * 1.5);
  EXPECT_GT(At(a, 56, 48).x(), 3 * room);
  // On the ball, only the lamp's reflection moves: the images differ nowhere further than
  // 3 px from either lamp's mirror pixel (its disc of 2 degrees is under a pixel in radius).
  const cv::Point2d lamps[2] = {MirrorPixel({0.5, 0.3, 0.8124038}),
                                MirrorPixel({-0.4, 0.2, 0.8944272})};
  int differing = 0;
  for (int r = 0; r < a.rows; ++r)
    for (int c = 0; c < a.cols; ++c) {
      if (std::hypot(c - kCx, r - kCy) > kRadius - 1 || At(a, r, c) == At(b, r, c)) continue;
      ++differing;
      EXPECT_LT(std::min(std::hypot(c - lamps[0].x, r - lamps[0].y),
                         std::hypot(c - lamps[1].x, r - lamps[1].y)),
                3)
          << "row " << r << " col " << c << ": " << At(a, r, c).transpose() << " vs "
          << At(b, r, c).transpose();
    }
  EXPECT_GT(differing, 0);
}

TEST(SphereEffects, ChromeLampReflectionSitsWhereTheGlossyHighlightDoes) {
  TempDir dir;
  RunScene(dir, BigScene(kTwoLights, R"("spheres": [)" + Ball(R"("material": "chrome")") +
                                         R"(], "output": {"format": "exr"})"));
  const char* names[2] = {"img_000.exr", "img_001.exr"};
  const Eigen::Vector3d lights[2] = {{0.5, 0.3, 0.8124038}, {-0.4, 0.2, 0.8944272}};
  // The lamp's disc is about a pixel across and sampled 4 x 4 per pixel, so its centroid is
  // quantised to about an eighth of a pixel; a quarter pixel leaves room for the asymmetry of
  // the mirror map.
  constexpr double kLampCentroidTolerancePx = 0.25;
  for (int i = 0; i < 2; ++i) {
    const cv::Mat rgb = ReadRgb(dir / "out/images" / names[i]);
    const cv::Point2d expected = MirrorPixel(lights[i]);
    double sum = 0, sx = 0, sy = 0;
    for (int r = 0; r < rgb.rows; ++r)
      for (int c = 0; c < rgb.cols; ++c)
        if (std::hypot(c - kCx, r - kCy) < kRadius - 1)  // Off the rim (the object shows there).
          if (const double g = Grey(rgb, r, c); g > 0) sum += g, sx += g * c, sy += g * r;
    ASSERT_GT(sum, 0);
    EXPECT_NEAR(sx / sum, expected.x, kLampCentroidTolerancePx) << names[i];
    EXPECT_NEAR(sy / sum, expected.y, kLampCentroidTolerancePx) << names[i];
  }
}

TEST(SphereEffects, ChromeRimIsFaintButAboveItsBlackBackdrop) {
  TempDir dir;
  RunScene(dir, BigScene(R"({"type": "list", "directions": [[0, 0, 1]]})",
                         R"("spheres": [)" +
                             Ball(R"("material": "chrome", "backdrop": {"radius_px": 40})") +
                             R"(], "environment": {})"));
  const cv::Mat image = ReadImage(dir / "out/images/img_000.png");  // 8-bit BGR.
  auto level = [&](int r, int c) { return static_cast<int>(image.at<cv::Vec3b>(r, c)[1]); };
  // The default backdrop, 0.004, rounds to one 8-bit level everywhere in it.
  EXPECT_EQ(level(36, 48 + 35), 1);
  EXPECT_EQ(level(36 - 36, 48), 1);
  // The rim reflects the room behind the ball: 0.8 x 0.02 x (1 + 0.5 r_y) with |r_y| < 0.6 this
  // close to the rim, 3 to 5 levels; never more than the room's brightest, 0.8 x 0.02 x 1.5 =
  // 0.024 (6 levels), above the backdrop by that much at most.
  constexpr int kFaintRimLevels = 6;
  int rim_pixels = 0;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const double d = std::hypot(c - kCx, r - kCy);
      if (d < kRadius - 1.5 || d > kRadius - 0.5) continue;
      ++rim_pixels;
      EXPECT_GT(level(r, c), level(36, 48 + 35)) << "row " << r << " col " << c;
      EXPECT_LE(level(r, c) - level(36, 48 + 35), kFaintRimLevels) << "row " << r << " col " << c;
    }
  EXPECT_GT(rim_pixels, 100);
  // Outside the backdrop the lit object shows (0.1 x n.l = 0.1: 25.5 levels, rounded either way).
  EXPECT_NEAR(level(2, 2), 25.5, 0.5);
}

TEST(SphereEffects, BackdropTableEdgeIsAStepBehindTheBall) {
  TempDir dir;
  RunScene(dir, BigScene(R"({"type": "list", "directions": [[0, 0, 1]]})",
                         R"("spheres": [)" +
                             Ball(R"("backdrop": {"radius_px": 40, "color": [0.01, 0.01, 0.01],
                                      "table_y_px": 50, "table_color": [0.05, 0.04, 0.03]})") +
                             R"(], "output": {"format": "exr"})"));
  const cv::Mat rgb = ReadRgb(dir / "out/images/img_000.exr");
  EXPECT_NEAR(At(rgb, 46, 82).x(), 0.01, kFloat);  // Above the edge, 35 px from the centre.
  EXPECT_NEAR(At(rgb, 54, 82).x(), 0.05, kFloat);  // Below it, 38.5 px from the centre.
  EXPECT_NEAR(At(rgb, 54, 82).z(), 0.03, kFloat);
  EXPECT_NEAR(At(rgb, 50, 82).x(), 0.03, kFloat);  // On the edge's row: half of each.
  EXPECT_NEAR(At(rgb, 2, 2).x(), 0.1, kFloat);     // The object outside the backdrop.
  const cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(54, 82), 0);  // A backdrop is not object surface.
  EXPECT_EQ(mask.at<uint8_t>(2, 2), 255);
}

TEST(SphereEffects, StandCoversTheLowerRimDownToTheBottom) {
  TempDir dir;
  RunScene(dir,
           BigScene(kTwoLights, R"("spheres": [)" +
                                    Ball(R"("stand": {"width_px": 8, "color": [0.3, 0.2, 0.1]})") +
                                    R"(], "output": {"format": "exr"})"));
  const cv::Mat rgb = ReadRgb(dir / "out/images/img_000.exr");
  // The post spans columns 44..52 from 0.8 x 30 = 24 px below the centre (row 60) down.
  for (int r : {62, 65, 66, 71}) EXPECT_NEAR(At(rgb, r, 48).x(), 0.3, kFloat) << "row " << r;
  EXPECT_NEAR(At(rgb, 65, 45).y(), 0.2, kFloat);  // The lower rim, hidden.
  // Its top row is half covered: half of 0.3 over the ball's dark diffuse part (at most 0.02).
  EXPECT_NEAR(At(rgb, 60, 48).x(), 0.15, 0.011);
  EXPECT_LT(At(rgb, 58, 48).x(), 0.05);                                 // Above it: the dark ball.
  EXPECT_NEAR(At(rgb, 70, 55).x(), 0.1 * 0.8124038, kFloat);            // Beside it: the object.
  EXPECT_NEAR(At(rgb, 70, 52).x(), (0.3 + 0.1 * 0.8124038) / 2, 1e-5);  // Its anti-aliased edge.
  const cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(70, 48), 0);
  EXPECT_EQ(mask.at<uint8_t>(70, 56), 255);
}

TEST(SphereEffects, SpheresMayBeCutByTheBorderUpToHalfTheShorterSide) {
  TempDir dir;
  // 64x48: radius 24 is half the shorter side, the centre two pixels from the bottom-left corner.
  RunScene(dir, Scene(kTwoLights,
                      R"("albedo": {"color": [0.1, 0.1, 0.1]}, "spheres": [
                           {"center_px": [2, 45], "radius_px": 24},
                           {"center_px": [63, 0], "radius_px": 15, "material": "chrome"}],
                         "output": {"format": "exr"})"));
  const cv::Mat rgb = ReadRgb(dir / "out/images/img_000.exr");
  const Eigen::Vector3d h =
      (Eigen::Vector3d(0.5, 0.3, 0.8124038) + Eigen::Vector3d::UnitZ()).normalized();
  cv::Point peak;
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  cv::minMaxLoc(grey(cv::Rect(0, 20, 30, 28)), nullptr, nullptr, nullptr, &peak);
  EXPECT_NEAR(peak.x, 2 + 24 * h.x(), 1);  // The glossy highlight, inside the image.
  EXPECT_NEAR(peak.y + 20, 45 - 24 * h.y(), 1);
  EXPECT_LT(At(rgb, 47, 0).x(), 0.05);  // The dark ball in the corner.
  const cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(47, 0), 0);
  EXPECT_EQ(mask.at<uint8_t>(0, 63), 0);
  EXPECT_EQ(mask.at<uint8_t>(24, 32), 255);
  EXPECT_EQ(ReadCapture(dir / "out/capture.json").spheres.size(), 2u);
}

TEST(SphereEffects, HintFalseKeepsTheSphereOutOfTheManifestButInTheTruth) {
  TempDir dir;
  RunScene(dir, BigScene(kTwoLights, R"("spheres": [)" + Ball(R"("hint": false)") + ", " +
                                         R"({"center_px": [10, 10], "radius_px": 5}])"));
  const Capture capture = ReadCapture(dir / "out/capture.json");
  ASSERT_EQ(capture.spheres.size(), 1u);
  EXPECT_EQ(capture.spheres[0].radius_px, 5);
  EXPECT_EQ(ReadImage(dir / "out/truth/mask.png").at<uint8_t>(36, 48), 0);
}

// A glossy ball whose highlight peaks far above full scale (strength 20), as EXR so nothing
// clips and the excess can be summed.
std::string HotBall(const std::string& extra) {
  return BigScene(
      R"({"type": "list", "directions": [[0.5, 0.3, 0.8124038]]})",
      R"("spheres": [)" + Ball(R"("strength": 20)") + R"(], "output": {"format": "exr"})" + extra);
}

TEST(SphereEffects, FlareSpreadsOnlyTheExcessOfClippingPixelsNearThem) {
  TempDir dir;
  RunScene(dir, HotBall(""), "plain");
  RunScene(dir,
           HotBall(R"(, "flare": {"bloom_radius_px": 2, "bloom_strength": 0.1, "star_points": 4,
                                  "star_length_px": 20, "star_strength": 0.2, "star_angle_deg": 0})"),
           "flared");
  const cv::Mat plain = ReadRgb(dir / "plain/images/img_000.exr");
  const cv::Mat flared = ReadRgb(dir / "flared/images/img_000.exr");
  double excess = 0, added = 0;
  cv::Point hottest;
  cv::Mat grey;
  cv::cvtColor(plain, grey, cv::COLOR_RGB2GRAY);
  cv::minMaxLoc(grey, nullptr, nullptr, nullptr, &hottest);
  for (int r = 0; r < plain.rows; ++r)
    for (int c = 0; c < plain.cols; ++c) {
      for (int k = 0; k < 3; ++k) {
        excess += std::max(0.0f, plain.at<cv::Vec3f>(r, c)[k] - 1);
        added += flared.at<cv::Vec3f>(r, c)[k] - plain.at<cv::Vec3f>(r, c)[k];
      }
      // Nothing changes beyond the streaks' length (20 px), plus the radius of the part of the
      // highlight above 1 (20 (n.h)^500 > 1 within 3.3 px) and the bilinear splat's pixel: 25.
      if (std::hypot(c - hottest.x, r - hottest.y) > 25) {
        EXPECT_EQ(At(flared, r, c), At(plain, r, c)) << "row " << r << " col " << c;
      }
    }
  ASSERT_GT(excess, 1);
  // Halo and streaks together carry 0.1 + 0.2 of the excess (all within the image here); float
  // sums of a few thousand terms agree to 1e-4 relative.
  EXPECT_NEAR(added / excess, 0.3, 1e-4);
  // A streak runs right (angle 0), beyond the halo (3 sigma = 6 px past the highlight): 12 px
  // right it shows; 10 px right and up, between the streaks and past the halo, nothing does.
  EXPECT_GT(Grey(flared, hottest.y, hottest.x + 12) - Grey(plain, hottest.y, hottest.x + 12), 1e-3);
  EXPECT_EQ(Grey(flared, hottest.y - 10, hottest.x + 10),
            Grey(plain, hottest.y - 10, hottest.x + 10));
}

TEST(SphereEffects, FlareWithoutClippingPixelsChangesNothing) {
  TempDir dir;
  // A highlight of strength 0.5 never reaches the threshold of 1.
  const std::string scene = BigScene(R"({"type": "list", "directions": [[0.5, 0.3, 0.8124038]]})",
                                     R"("spheres": [)" + Ball(R"("strength": 0.5)") + "]");
  RunScene(dir, scene, "plain");
  RunScene(dir, scene.substr(0, scene.size() - 1) + R"(, "flare": {}})", "flared");
  EXPECT_EQ(cv::norm(ReadImage(dir / "plain/images/img_000.png"),
                     ReadImage(dir / "flared/images/img_000.png"), cv::NORM_INF),
            0);
}

TEST(SphereEffects, NewKeysSwitchedOffChangeNothing) {
  TempDir dir;
  RunScene(dir, BigScene(kTwoLights, R"("spheres": [)" + Ball("") + "]"), "plain");
  RunScene(
      dir,
      BigScene(
          kTwoLights,
          R"("spheres": [)" +
              Ball(R"("material": "glossy", "backdrop": false, "stand": false, "hint": true)") +
              R"(], "flare": false, "environment": false)"),
      "off");
  for (const char* name : {"images/img_000.png", "images/img_001.png", "truth/mask.png"})
    EXPECT_EQ(
        cv::norm(ReadImage(dir / "plain" / name), ReadImage(dir / "off" / name), cv::NORM_INF), 0)
        << name;
}

TEST(SphereEffects, TheNewSampleScenesSimulate) {
  TempDir dir;
  SimulateOptions options;
  options.quiet = true;
  const fs::path samples = fs::path(PTM_SOURCE_DIR) / "samples";
  const SimulateSummary chrome = Simulate(samples / "chrome_ball.json", dir / "chrome", options);
  EXPECT_EQ(chrome.images, 24);
  EXPECT_EQ(chrome.effects,
            "lambert,sphere,chrome,environment,backdrop,stand,vignetting,exposure,flare,noise,"
            "response,png8");
  EXPECT_EQ(Simulate(samples / "small_spheres.json", dir / "small", options).images, 24);
  EXPECT_EQ(ReadCapture(dir / "small/capture.json").spheres.size(), 1u);  // One without a hint.
  EXPECT_EQ(Simulate(samples / "border_spheres.json", dir / "border", options).images, 12);
}

void ExpectSceneError(const std::string& extra, const std::string& needle) {
  ExpectSceneTextError(BigScene(kTwoLights, extra), needle);
}

TEST(SphereEffects, BadValuesThrowNamingTheKey) {
  auto spheres = [](const std::string& ball) { return R"("spheres": [)" + Ball(ball) + "]"; };
  ExpectSceneError(spheres(R"("material": "gold")"), "spheres[0].material");
  ExpectSceneError(spheres(R"("material": "chrome", "exponent": 40)"), "spheres[0].exponent");
  ExpectSceneError(spheres(R"("reflectance": 0.5)"), "spheres[0].reflectance");
  ExpectSceneError(spheres(R"("material": "chrome", "reflectance": 1.5)"),
                   "spheres[0].reflectance");
  ExpectSceneError(spheres(R"("backdrop": {"radius_px": 20})"), "spheres[0].backdrop.radius_px");
  ExpectSceneError(spheres(R"("backdrop": {"table_color": [0.1, 0.1, 0.1]})"),
                   "spheres[0].backdrop.table_color");
  ExpectSceneError(spheres(R"("stand": {"wdith_px": 4})"), "wdith_px");
  ExpectSceneError(spheres(R"("stand": {"width_px": 0})"), "spheres[0].stand.width_px");
  ExpectSceneError(spheres(R"("hint": 0)"), "spheres[0].hint");
  ExpectSceneError(R"("spheres": [{"center_px": [96, 10], "radius_px": 20}])",
                   "spheres[0].center_px");
  ExpectSceneError(spheres("") + R"(, "environment": {})", "no sphere is chrome");
  ExpectSceneError(spheres(R"("material": "chrome")") +
                       R"(, "environment": {"windows": [{"direction": [0, 0, 0]}]})",
                   "environment.windows[0].direction");
  ExpectSceneError(
      spheres(R"("material": "chrome")") + R"(, "environment": {"floor": {"elevation_deg": 95}})",
      "environment.floor.elevation_deg");
  ExpectSceneError(R"("flare": {"star_points": -1})", "flare.star_points");
  ExpectSceneError(R"("flare": {"threshold": 0})", "flare.threshold");
  ExpectSceneError(R"("flare": 3)", "flare");
}

// The lens' blur: a Gaussian point spread of sigma_px. The ball's rim (a step from the ball's
// grey to the background's, 4 px blur) widens from about a pixel to the Gaussian's 25-75%
// width, 1.349 sigma; what the image holds is kept (the border reflects a uniform background,
// so nothing is lost or added there); a sigma out of range or an unknown key is an error.
TEST(SphereEffects, BlurSpreadsEveryEdgeByTheLensSigma) {
  TempDir dir;
  const std::string ball = R"("spheres": [)" + Ball("") + R"(], "output": {"format": "exr"})";
  RunScene(dir, BigScene(kTwoLights, ball), "sharp");
  const SimulateSummary blurred =
      RunScene(dir, BigScene(kTwoLights, ball + R"(, "blur": {"sigma_px": 3})"), "blurred");
  EXPECT_NE(blurred.effects.find("blur"), std::string::npos) << blurred.effects;
  const cv::Mat sharp = ReadRgb(dir / "sharp/images/img_001.exr");
  const cv::Mat soft = ReadRgb(dir / "blurred/images/img_001.exr");
  // The 25-75% width of the rim on the ball's horizontal diameter, left side (x from 8 to 28).
  const auto width = [](const cv::Mat& rgb) {
    const int row = static_cast<int>(kCy);
    const double outside = Grey(rgb, row, 2), inside = Grey(rgb, row, 30);
    double lo = 0, hi = 0;
    for (int c = 2; c < 30; ++c) {
      const double a = (Grey(rgb, row, c) - outside) / (inside - outside);
      const double b = (Grey(rgb, row, c + 1) - outside) / (inside - outside);
      if (a < 0.25 && b >= 0.25) lo = c + (0.25 - a) / (b - a);
      if (a < 0.75 && b >= 0.75) hi = c + (0.75 - a) / (b - a);
    }
    return hi - lo;
  };
  EXPECT_LT(width(sharp), 1.5);
  // Blurring the sharp edge adds its width in quadrature (within 10%: the ball's shading slopes).
  EXPECT_NEAR(width(soft), std::hypot(1.349 * 3, width(sharp)), 0.1 * 1.349 * 3);
  EXPECT_NEAR(cv::sum(soft)[1] / cv::sum(sharp)[1], 1, 1e-3);
  ExpectSceneTextError(BigScene(kTwoLights, ball + R"(, "blur": {"sigma_px": 0})"), "sigma_px");
  ExpectSceneTextError(BigScene(kTwoLights, ball + R"(, "blur": {"sigma": 1})"), "sigma");
}

// A lens blurs the light before the pixels integrate it, so a lamp's disc smaller than a pixel
// spreads from where in its pixel it lies. A chrome ball (no room: only the lamp shows on it)
// moved by 0.3 px keeps its lamp's disc (0.25 px across) in the same pixel; the blurred
// highlight's centroid follows it by 0.3 px (within 0.02: the disc's centroid is not quite its
// mirror point, and the window's edge holds 1e-4 of the blur), its total the same (within 2%:
// the disc's share of the lamp's sub-samples). Blurring the pixels instead spread it from the
// pixel's centre in both: no move at all.
TEST(SphereEffects, BlurSpreadsASubPixelLampFromWhereItLies) {
  TempDir dir;
  const Eigen::Vector3d light(0.5, 0.3, 0.8124038);
  const auto centroid = [&](double dx, const std::string& name) {
    const std::string ball = R"({"center_px": [)" + std::to_string(kCx + dx) +
                             R"(, 36], "radius_px": 30, "material": "chrome",
                                 "lamp_radius_deg": 0.5})";
    RunScene(dir,
             BigScene(kTwoLights, R"("spheres": [)" + ball +
                                      R"(], "blur": {"sigma_px": 1}, "output": {"format": "exr"})"),
             name);
    const cv::Mat rgb = ReadRgb(dir / name / "images/img_000.exr");
    const cv::Point2d m = MirrorPixel(light) + cv::Point2d(dx, 0);
    double sum = 0, sx = 0, sy = 0;
    for (int r = static_cast<int>(m.y) - 5; r <= static_cast<int>(m.y) + 5; ++r)
      for (int c = static_cast<int>(m.x) - 5; c <= static_cast<int>(m.x) + 5; ++c) {
        const double v = Grey(rgb, r, c);
        sum += v, sx += v * c, sy += v * r;
      }
    EXPECT_NEAR(sx / sum, m.x, 0.02) << name;
    EXPECT_NEAR(sy / sum, m.y, 0.02) << name;
    return cv::Point3d(sx / sum, sy / sum, sum);
  };
  const cv::Point3d a = centroid(0, "here"), b = centroid(0.3, "moved");
  // Both discs lie in one pixel (column 56 spans 55.5-56.5).
  ASSERT_EQ(std::lround(MirrorPixel(light).x), std::lround(MirrorPixel(light).x + 0.3));
  EXPECT_NEAR(b.x - a.x, 0.3, 0.02);
  EXPECT_NEAR(b.y - a.y, 0, 0.02);
  EXPECT_NEAR(b.z / a.z, 1, 0.02);
}

// A lens sees beyond the frame: a ball cut by the border blurs into the frame as itself, not as
// its reflection in the border. The same ball in a frame cut 20 px left of its right edge
// (columns 0-59) and in the whole frame (0-95): the last columns of the cut frame agree with the
// whole frame's to float rounding (1e-5 of full scale), where reflecting the border moved them
// by up to 0.046 of full scale.
TEST(SphereEffects, BlurOfABallCutByTheBorderIsTheBallsOwn) {
  TempDir dir;
  const std::string ball =
      R"("spheres": [)" + Ball("") + R"(], "blur": {"sigma_px": 1.5}, "output": {"format": "exr"})";
  RunScene(dir, BigScene(kTwoLights, ball), "whole");
  RunScene(dir, Scene(kTwoLights, R"("albedo": {"color": [0.1, 0.1, 0.1]}, )" + ball, 60, 72),
           "cut");
  const cv::Mat whole = ReadRgb(dir / "whole/images/img_000.exr");
  const cv::Mat cut = ReadRgb(dir / "cut/images/img_000.exr");
  double worst = 0;
  for (int r = 0; r < cut.rows; ++r)
    for (int c = 50; c < cut.cols; ++c)
      worst = std::max(worst,
                       cv::norm(whole.at<cv::Vec3f>(r, c) - cut.at<cv::Vec3f>(r, c), cv::NORM_INF));
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace ptm
