// Hard turntable captures: the whole frame turning (black beyond the image's edges), spheres that
// ride on the table, angles drawn at random, the samples that combine them, and the reader's
// errors for their keys.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "capture/base/error.h"
#include "capture/manifest.h"
#include "capture/sim/scene.h"
#include "tests/capture/sim/simulate_helpers.h"

namespace ptm {
namespace {
using namespace sim_test;

const char* kOverhead = R"({"type": "list", "directions": [[0, 0, 1], [0, 0, 1]]})";

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// R(angle) (q - c) + c in (column, row) with y up: where object point q shows at `deg`.
Eigen::Vector2d Turned(const Eigen::Vector2d& q, const Eigen::Vector2d& c, double deg) {
  const double a = deg * std::numbers::pi / 180, dx = q.x() - c.x(), dy = c.y() - q.y();
  return {c.x() + std::cos(a) * dx - std::sin(a) * dy,
          c.y() - (std::sin(a) * dx + std::cos(a) * dy)};
}

TEST(TurntableEffects, WholeFrameTurnsEverythingAndShowsBlackBeyondTheImage) {
  TempDir dir;
  // A flat grey object lit from overhead: every pixel that sees it is 0.5 exactly, so what is
  // left is the part of the pixel inside the turned image.
  RunScene(dir,
           Scene(kOverhead, R"("albedo": {"color": [0.5, 0.5, 0.5]}, "output": {"format": "exr"},
                                   "turntable": {"frame": "whole", "angles_deg": [0, 45]})"));
  const cv::Mat first = ReadRgb(dir / "out/images/img_000.exr");
  const cv::Mat turned = ReadRgb(dir / "out/images/img_001.exr");
  double lo, hi;
  cv::minMaxLoc(first.reshape(1), &lo, &hi);
  EXPECT_EQ(lo, 0.5);  // The reference pose is whole: no black anywhere.
  EXPECT_EQ(hi, 0.5);
  for (const auto& [r, c] :
       {std::pair{0, 0}, std::pair{0, 63}, std::pair{47, 0}, std::pair{47, 63}})
    EXPECT_EQ(At(turned, r, c), Eigen::Vector3d::Zero()) << r << " " << c;  // Exactly black.
  EXPECT_EQ(At(turned, 24, 32).x(), 0.5);
  // Every pixel against the closed form: 0.5 times 0.5 + how far its object point is inside the
  // image's edge, clamped to [0, 1] (a one-pixel soft edge). Float arithmetic in the renderer.
  const Eigen::Vector2d centre(31.5, 23.5);
  int black = 0, soft = 0;
  for (int r = 0; r < turned.rows; ++r) {
    for (int c = 0; c < turned.cols; ++c) {
      const Eigen::Vector2d q = Turned({c, r}, centre, -45);  // The object point seen here.
      const double inside = std::min({q.x() + 0.5, 63.5 - q.x(), q.y() + 0.5, 47.5 - q.y()});
      const double expected = 0.5 * std::clamp(0.5 + inside, 0.0, 1.0);
      ASSERT_NEAR(At(turned, r, c).x(), expected, 1e-5) << r << " " << c;
      black += expected == 0, soft += expected > 0 && expected < 0.5;
    }
  }
  EXPECT_GT(black, 200);  // The four corner triangles.
  EXPECT_GT(soft, 20);
  const nlohmann::json truth = ReadJson(dir / "out/truth/turntable.json");
  EXPECT_EQ(truth["frame"], "whole");
  EXPECT_FALSE(truth.contains("surround_radius_px"));
  // The truth is the reference pose, which is whole: the mask keeps every pixel.
  EXPECT_EQ(cv::countNonZero(ReadImage(dir / "out/truth/mask.png") != 255), 0);
}

TEST(TurntableEffects, DiscFrameStillRepeatsTheBorderWhereWholeShowsBlack) {
  TempDir dir;
  // Today's behaviour, kept as the default: a surround disc larger than the image turns all of
  // it, and what comes in from beyond the edge is the border, not black.
  RunScene(dir,
           Scene(kOverhead, R"("albedo": {"color": [0.5, 0.5, 0.5]}, "output": {"format": "exr"},
                                   "turntable": {"surround_radius_px": 100, "angles_deg": [0, 45]})"));
  EXPECT_EQ(At(ReadRgb(dir / "out/images/img_001.exr"), 0, 0).x(), 0.5);
  EXPECT_TRUE(ReadJson(dir / "out/truth/turntable.json").contains("surround_radius_px"));
}

// Two balls on an 80x80 table turning about (40, 40): a black matte one (no highlight, albedo 0:
// it is its coverage exactly) to find the disc, and a glossy one for the highlight.
std::string TableScene() {
  return Scene(R"({"type": "list", "directions": [[0.3, 0.2, 0.9327379], [0.3, 0.2, 0.9327379],
                                                   [0.3, 0.2, 0.9327379]]})",
               R"("albedo": {"color": [0.5, 0.5, 0.5]}, "output": {"format": "exr"},
                  "spheres": [{"center_px": [58, 40], "radius_px": 10, "albedo": [0, 0, 0],
                               "strength": 0, "on_table": true},
                              {"center_px": [40, 18], "radius_px": 12, "on_table": true}],
                  "turntable": {"center_px": [40, 40], "frame": "whole", "angles_deg": [0, 90, -60]})",
               80, 80);
}

TEST(TurntableEffects, SpheresOnTheTableTurnWithItAndTheTruthSaysWhere) {
  TempDir dir;
  RunScene(dir, TableScene());
  const Eigen::Vector2d centre(40, 40);
  const nlohmann::json truth = ReadJson(dir / "out/truth/turntable.json");
  const Eigen::Vector3d l = Eigen::Vector3d(0.3, 0.2, 0.9327379).normalized();
  const Eigen::Vector3d h = (l + Eigen::Vector3d::UnitZ()).normalized();
  // The rim is supersampled 4x4, so the coverage centroid of a disc of radius 10 lands within
  // a few hundredths of a pixel of its centre, and its area within a fraction of a pixel of
  // pi r^2 (measured: 0.02 px and 0.22 px^2 at most, at the off-grid centre of -60 degrees).
  constexpr double kDiscCentroidPx = 0.05, kDiscAreaPx2 = 0.5;
  // As SphereHighlightSitsAtTheMirrorDirectionAndIsMasked: the lobe is slightly asymmetric
  // (measured: 0.03 px at most).
  constexpr double kHighlightCentroidPx = 0.1;
  for (int i = 0; i < 3; ++i) {
    const double angle = truth["images"][i]["turntable_deg"].get<double>();
    const nlohmann::json& spheres = truth["images"][i]["spheres"];
    ASSERT_EQ(spheres.size(), 2u);
    const Eigen::Vector2d black = Turned({58, 40}, centre, angle);
    const Eigen::Vector2d glossy = Turned({40, 18}, centre, angle);
    EXPECT_EQ(spheres[0]["index"], 0);
    EXPECT_NEAR(spheres[0]["center_px"][0].get<double>(), black.x(), 1e-9) << i;
    EXPECT_NEAR(spheres[0]["center_px"][1].get<double>(), black.y(), 1e-9) << i;
    EXPECT_NEAR(spheres[1]["center_px"][0].get<double>(), glossy.x(), 1e-9) << i;
    EXPECT_NEAR(spheres[1]["center_px"][1].get<double>(), glossy.y(), 1e-9) << i;
    EXPECT_EQ(spheres[1]["radius_px"], 12);

    const cv::Mat rgb = ReadRgb(dir / "out/images" / ("img_00" + std::to_string(i) + ".exr"));
    const double flat = 0.5 * l.z();  // The object, flat grey: what the black ball hides.
    double sum = 0, sx = 0, sy = 0, peak = 0, hsum = 0, hx = 0, hy = 0;
    for (int r = 0; r < rgb.rows; ++r)
      for (int c = 0; c < rgb.cols; ++c) {
        const double v = At(rgb, r, c).x();
        if (std::hypot(c - black.x(), r - black.y()) < 13) {
          const double w = (flat - v) / flat;  // The ball's coverage of the pixel.
          sum += w, sx += w * c, sy += w * r;
        }
        if (std::hypot(c - glossy.x(), r - glossy.y()) < 12) peak = std::max(peak, v);
      }
    EXPECT_NEAR(sx / sum, black.x(), kDiscCentroidPx) << i;
    EXPECT_NEAR(sy / sum, black.y(), kDiscCentroidPx) << i;
    EXPECT_NEAR(sum, std::numbers::pi * 100, kDiscAreaPx2) << i;  // All of it drawn, there.
    // Lit by the camera-frame light, the highlight is at the same place on the moved ball, 2.2 px
    // from its centre; pixels within 9 px of it are wholly on the ball (none of the bright grey
    // object at its rim).
    for (int r = 0; r < rgb.rows; ++r)
      for (int c = 0; c < rgb.cols; ++c)
        if (double w = At(rgb, r, c).x() - 0.1 * peak;
            w > 0 && std::hypot(c - glossy.x(), r - glossy.y()) < 9)
          hsum += w, hx += w * c, hy += w * r;
    EXPECT_GT(peak, 0.5);
    EXPECT_NEAR(hx / hsum, glossy.x() + 12 * h.x(), kHighlightCentroidPx) << i;
    EXPECT_NEAR(hy / hsum, glossy.y() - 12 * h.y(), kHighlightCentroidPx) << i;
  }
  // They move, so the manifest gives no fixed hint for them; the truth maps are the reference.
  EXPECT_TRUE(ReadCapture(dir / "out/capture.json").spheres.empty());
  const cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(40, 58), 0);
  EXPECT_EQ(mask.at<uint8_t>(18, 40), 0);
  EXPECT_EQ(mask.at<uint8_t>(56, 49), 255);  // Where the black ball is at -60 degrees.
}

TEST(TurntableEffects, FixedSpheresKeepTheirHintAndTheTruthListsNoCentres) {
  TempDir dir;
  RunScene(dir, Scene(kOverhead, R"("spheres": [{"center_px": [20, 20], "radius_px": 8}],
                                   "turntable": {"angles_deg": [0, 30]})"));
  EXPECT_EQ(ReadCapture(dir / "out/capture.json").spheres.size(), 1u);
  EXPECT_FALSE(ReadJson(dir / "out/truth/turntable.json")["images"][1].contains("spheres"));
}

std::vector<double> RandomAngles(const std::string& lights, const std::string& seed,
                                 double spread) {
  const std::string text =
      Scene(lights, R"("seed": )" + seed + R"(, "turntable": {"random_deg": )" +
                        std::to_string(spread) + "}");
  return sim::ParseScene(text, "random.json").turntable->angles_deg;
}

TEST(TurntableEffects, RandomAnglesLieWithinTheSpreadStartAtZeroAndAreReproducible) {
  const char* spiral = R"({"type": "spiral", "count": 50})";
  const std::vector<double> angles = RandomAngles(spiral, "5", 30);
  ASSERT_EQ(angles.size(), 50u);
  EXPECT_EQ(angles[0], 0);  // The reference pose, exactly.
  std::set<double> distinct(angles.begin(), angles.end());
  EXPECT_EQ(distinct.size(), angles.size());
  double lo = 0, hi = 0;
  for (double a : angles) {
    EXPECT_GE(a, -30);
    EXPECT_LE(a, 30);
    lo = std::min(lo, a), hi = std::max(hi, a);
  }
  // 49 uniform draws: the extremes come within a few degrees of the ends (not a narrow band,
  // not one side only). The chance either stays 6 degrees short is 2 (0.9)^49 < 1%, and the
  // draws are deterministic, so this either always passes or never does.
  EXPECT_LT(lo, -24);
  EXPECT_GT(hi, 24);
  EXPECT_EQ(RandomAngles(spiral, "5", 30), angles);  // The same seed, the same angles.
  EXPECT_NE(RandomAngles(spiral, "6", 30), angles);
  // Independent of the light order: another light set of the same count, the same angles; and
  // more images keep the earlier ones.
  EXPECT_EQ(
      RandomAngles(R"({"type": "rings", "rings": [{"elevation_deg": 30, "count": 50}]})", "5", 30),
      angles);
  const std::vector<double> more = RandomAngles(R"({"type": "spiral", "count": 60})", "5", 30);
  EXPECT_EQ(std::vector<double>(more.begin(), more.begin() + 50), angles);
  // Not in the order of the images: the angles do not grow with the index (nor the elevation).
  int rises = 0;
  for (size_t i = 2; i < angles.size(); ++i) rises += angles[i] > angles[i - 1];
  EXPECT_GT(rises, 10);
  EXPECT_LT(rises, 38);
}

TEST(TurntableEffects, RandomAnglesReachTheManifestAndTheTruth) {
  TempDir dir;
  RunScene(dir, Scene(R"({"type": "spiral", "count": 6})", R"("turntable": {"random_deg": 90})"));
  const Capture capture = ReadCapture(dir / "out/capture.json");
  const nlohmann::json truth = ReadJson(dir / "out/truth/turntable.json");
  for (size_t i = 0; i < 6; ++i)
    EXPECT_NEAR(*capture.images[i].turntable_deg, truth["angles_deg"][i].get<double>(), 1e-9);
  EXPECT_EQ(*capture.images[0].turntable_deg, 0);
  EXPECT_NE(*capture.images[1].turntable_deg, 0);
}

TEST(TurntableEffects, TheHardSampleScenesSimulate) {
  TempDir dir;
  SimulateOptions options;
  options.quiet = true;
  const fs::path samples = fs::path(PTM_SOURCE_DIR) / "samples";
  for (const char* name : {"turntable_hard", "turntable_spin"}) {
    const SimulateSummary s =
        Simulate(samples / (std::string(name) + ".json"), dir / name, options);
    EXPECT_EQ(s.images, 40) << name;
    EXPECT_EQ(s.heldout, 16) << name;
    EXPECT_EQ(s.width, 400);
    EXPECT_EQ(s.effects, "lambert,shadows,turntable,sphere,noise,png8") << name;
    EXPECT_TRUE(ReadCapture(dir / name / "capture.json").spheres.empty()) << name;
    const nlohmann::json truth = ReadJson(dir / name / "truth/turntable.json");
    EXPECT_EQ(truth["frame"], "whole");
    EXPECT_EQ(truth["images"][7]["spheres"].size(), 1u);
  }
  // The spin sample's angles spread over most of the circle.
  const nlohmann::json spin = ReadJson(dir / "turntable_spin/truth/turntable.json");
  double lo = 0, hi = 0;
  for (double a : spin["angles_deg"].get<std::vector<double>>())
    lo = std::min(lo, a), hi = std::max(hi, a);
  EXPECT_LT(lo, -120);
  EXPECT_GT(hi, 120);
}

void ExpectSceneError(const std::string& extra, const std::string& needle) {
  ExpectSceneTextError(Scene(kOverhead, extra), needle);
}

TEST(TurntableEffects, BadKeysThrowNamingTheKey) {
  auto table = [](const std::string& keys) { return R"("turntable": {)" + keys + "}"; };
  ExpectSceneError(table(R"("frame": "whole", "max_deg": 10, "surround_radius_px": 20)"),
                   "turntable.surround_radius_px");
  ExpectSceneError(table(R"("frame": "whole", "max_deg": 10, "surround_albedo": [0, 0, 0])"),
                   "turntable.surround_albedo");
  ExpectSceneError(table(R"("frame": "square", "max_deg": 10)"), "turntable.frame");
  ExpectSceneError(table(R"("random_deg": 10, "max_deg": 10)"), "exactly one of");
  ExpectSceneError(table(R"("random_deg": 10, "angles_deg": [0, 5])"), "exactly one of");
  ExpectSceneError(table(R"("random_deg": 200)"), "turntable.random_deg");
  ExpectSceneError(table(R"("random_deg": -5)"), "turntable.random_deg");
  const std::string ball = R"({"center_px": [20, 20], "radius_px": 8, "on_table": true)";
  ExpectSceneError(R"("spheres": [)" + ball + "}]", "spheres[0].on_table: needs a turntable");
  ExpectSceneError(R"("spheres": [)" + ball + R"(, "hint": true}], )" + table(R"("max_deg": 5)"),
                   "spheres[0].hint");
  ExpectSceneError(R"("spheres": [)" + ball + R"(, "stand": true}], )" + table(R"("max_deg": 5)"),
                   "spheres[0].stand");
  ExpectSceneError(R"("spheres": [)" + ball + R"(, "backdrop": {}}], )" + table(R"("max_deg": 5)"),
                   "spheres[0].backdrop");
  ExpectSceneError(R"("spheres": [{"center_px": [20, 20], "radius_px": 8, "on_table": 1}], )" +
                       table(R"("max_deg": 5)"),
                   "spheres[0].on_table");
}

}  // namespace
}  // namespace ptm
