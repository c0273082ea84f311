// The lights stage on simulator scenes (ptm::Simulate, a glossy sphere of radius 30 px in a
// 120x90 8-bit image): accuracy against truth/lights_camera.lp with and without hints, a
// highlight near the rim, a sphere cut by the image border, no sphere at all, what the Ceres
// refinement adds, the uncertainty's scale, and the files the stage writes.
#include "lights/lights.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/base/error.h"
#include "capture/manifest.h"
#include "lights/lights_io.h"
#include "tests/lights/lights_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using test::LightErrors;

// At radius 30 px a light error of 0.1 degrees is a normal error of 0.05 degrees, i.e. the
// highlight or the centre off by 0.03 px: a few times what the refinement reaches on these
// noise-free 8-bit scenes (0.01-0.03 degrees mean), so it fails on a real regression only.
constexpr double kMeanDeg = 0.1;
// The worst light: 0.3 degrees (0.08 px), three times the mean tolerance.
constexpr double kWorstDeg = 0.3;
// The closed form (image-space centroid, algebraic circle) is biased by foreshortening and
// pixel integration: about 0.1-0.15 degrees mean, up to 0.3-0.5 near the rim.
constexpr double kClosedMeanDeg = 0.3;
// Sphere geometry from ~190 edge points with 0.05 px scatter.
constexpr double kGeomPx = 0.05;

const char* kSpiral =
    R"({"type": "spiral", "count": 24, "min_elevation_deg": 15, "max_elevation_deg": 75})";
const char* kCentred = R"({"center_px": [60, 45], "radius_px": 30})";

LightsOptions Quiet() {
  LightsOptions o;
  o.quiet = true;
  return o;
}

TEST(LightsSimulated, RecoversTheLightsOfAHintedSphere) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kCentred));
  const LightsResult r = FindLights(ReadCapture(cap), Quiet());
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_TRUE(r.spheres[0].from_hint);
  EXPECT_NEAR(r.spheres[0].geom.x(), 60, kGeomPx);
  EXPECT_NEAR(r.spheres[0].geom.y(), 45, kGeomPx);
  EXPECT_NEAR(r.spheres[0].geom.z(), 30, kGeomPx);
  EXPECT_EQ(r.summary.ok, 24);
  const auto e = LightErrors(r, test::TruthLights(dir / "sim"));
  EXPECT_EQ(e.n, 24);
  EXPECT_LT(e.mean, kMeanDeg);
  EXPECT_LT(e.max, kWorstDeg);
  const auto closed = LightErrors(r, test::TruthLights(dir / "sim"), LightStatus::kOk, true);
  EXPECT_LT(closed.mean, kClosedMeanDeg);
  EXPECT_LT(e.mean, closed.mean) << "the refinement should improve on the closed form";
}

TEST(LightsSimulated, FindsTheSphereWithoutAHint) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(
      dir.path(), test::SphereScene(kSpiral, R"({"center_px": [70.3, 40.6], "radius_px": 27.5})"));
  Capture capture = ReadCapture(cap);
  capture.spheres.clear();
  const LightsResult r = FindLights(capture, Quiet());
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_FALSE(r.spheres[0].from_hint);
  EXPECT_NEAR(r.spheres[0].geom.x(), 70.3, kGeomPx);
  EXPECT_NEAR(r.spheres[0].geom.y(), 40.6, kGeomPx);
  EXPECT_NEAR(r.spheres[0].geom.z(), 27.5, kGeomPx);
  const auto e = LightErrors(r, test::TruthLights(dir / "sim"));
  EXPECT_EQ(e.n, 24);
  EXPECT_LT(e.mean, kMeanDeg);
  EXPECT_LT(e.max, kWorstDeg);
}

// Lamps 1-4 degrees above the horizon: the highlight sits at 0.7 of the radius, squeezed to
// 0.7 of its width along the radius, where an image-space centroid is most biased. (Among
// ordinary lamps, as in a real dome: with grazing light alone the background is nearly as dark
// as the sphere and the rim's contrast, not the highlight, limits the accuracy.)
TEST(LightsSimulated, GrazingLightsPutTheHighlightNearTheRim) {
  test::LightsTempDir dir;
  const char* lights =
      R"({"type": "rings", "rings": [{"elevation_deg": 1, "count": 6}, {"elevation_deg": 4, "count": 6, "azimuth_offset_deg": 30},
                            {"elevation_deg": 35, "count": 8}, {"elevation_deg": 60, "count": 6, "azimuth_offset_deg": 20}]})";
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(lights, kCentred));
  LightsResult r = FindLights(ReadCapture(cap), Quiet());
  r.images.resize(12);  // The grazing ones.
  const auto e = LightErrors(r, test::TruthLights(dir / "sim"));
  EXPECT_EQ(e.n, 12);
  EXPECT_LT(e.mean, kMeanDeg);
  EXPECT_LT(e.max, kWorstDeg);
}

// A sphere whose left 12 px lie outside the image: found without a hint, outline from the arc.
TEST(LightsSimulated, SphereTouchingTheImageBorder) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(
      dir.path(), test::SphereScene(kSpiral, R"({"center_px": [18, 45], "radius_px": 30})"));
  Capture capture = ReadCapture(cap);
  capture.spheres.clear();
  const LightsResult r = FindLights(capture, Quiet());
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_NEAR(r.spheres[0].geom.x(), 18, 2 * kGeomPx);  // A 250-degree arc: a little looser.
  EXPECT_NEAR(r.spheres[0].geom.y(), 45, kGeomPx);
  EXPECT_NEAR(r.spheres[0].geom.z(), 30, 2 * kGeomPx);
  const auto e = LightErrors(r, test::TruthLights(dir / "sim"));
  EXPECT_GE(e.n, 20);  // Highlights that fall off the image are no-highlight, not wrong.
  EXPECT_LT(e.mean, kMeanDeg);
  EXPECT_LT(e.max, kWorstDeg);
}

TEST(LightsSimulated, NoSphereIsAnInputErrorThatSaysWhatToDo) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, ""));
  try {
    FindLights(ReadCapture(cap), Quiet());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no glossy sphere found"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("hint"), std::string::npos) << e.what();
  }
}

// With sensor noise the formal (covariance) uncertainty should describe the actual errors:
// most within two standard deviations, and not wildly pessimistic either.
TEST(LightsSimulated, UncertaintyMatchesTheErrorsUnderNoise) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(
      dir.path(),
      test::SphereScene(
          R"({"type": "spiral", "count": 40, "min_elevation_deg": 15, "max_elevation_deg": 75})",
          R"({"center_px": [60, 45], "radius_px": 30, "exponent": 150, "strength": 0.6})", 120, 90,
          R"(, "noise": {"sigma": 0.02})"));
  const LightsResult r = FindLights(ReadCapture(cap), Quiet());
  const auto truth = test::TruthLights(dir / "sim");
  int within = 0, n = 0;
  double ratio = 0;
  for (const ImageLight& im : r.images) {
    if (im.status != LightStatus::kOk) continue;
    ASSERT_TRUE(std::isfinite(im.uncertainty_deg));
    const double e = test::AngleDeg(im.light_in_camera, truth.at(im.path.filename().string()));
    within += e <= 2 * im.uncertainty_deg;
    ratio += e / im.uncertainty_deg;
    ++n;
  }
  ASSERT_GE(n, 36);
  EXPECT_GE(within, 0.8 * n);  // Gaussian: 86% of 2D errors within 2 sigma of the worst axis.
  EXPECT_GT(ratio / n, 0.2);   // Not an order of magnitude too pessimistic.
}

TEST(LightsSimulated, StageWritesVersionedFilesAndAFittableManifest) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kCentred));
  const LightsSummary s = RunLights(cap, dir / "out", Quiet());
  EXPECT_EQ(s.written, 24);
  const LightsFile file = ReadLightsJson(dir / "out" / "lights.json");
  EXPECT_EQ(file.spheres, 1);
  ASSERT_EQ(file.images.size(), 24u);
  EXPECT_EQ(file.images[0].status, LightStatus::kOk);
  ASSERT_TRUE(file.images[0].light_in_camera.has_value());
  const Capture out = ReadCapture(dir / "out" / "capture.json");
  ASSERT_EQ(out.images.size(), 24u);
  EXPECT_EQ(out.images[3].path, ReadCapture(cap).images[3].path);  // Still the originals.
  EXPECT_TRUE(out.images[3].light_in_object.has_value());          // Manual: both frames.
  EXPECT_NEAR(test::AngleDeg(*out.images[3].light_in_camera, *file.images[3].light_in_camera), 0,
              1e-9);
  const auto lp = ReadLp(dir / "out" / "lights.lp");
  ASSERT_EQ(lp.size(), 24u);
  EXPECT_FALSE(ResolveLpImage(lp[5].name, dir / "out").empty());
  for (const char* f : {"polar.png", "contact_sheet.png", "000_img_000.png"})
    EXPECT_TRUE(fs::exists(dir / "out" / "overlays" / f)) << f;

  // A newer format_version is refused with a message naming the file.
  nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "out" / "lights.json"));
  j["format_version"] = kLightsFormatVersion + 1;
  std::ofstream(dir / "newer.json") << j.dump();
  EXPECT_THROW(ReadLightsJson(dir / "newer.json"), InputError);
}

// Turntable: the lamps are found in the camera frame; light_in_object is register's job.
TEST(LightsSimulated, TurntableCaptureGetsCameraFrameLightsOnly) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(
      dir.path(),
      test::SphereScene(
          kSpiral, R"({"center_px": [95, 25], "radius_px": 22})", 120, 90,
          R"(, "turntable": {"center_px": [40, 55], "max_deg": 20, "surround_radius_px": 30})"));
  RunLights(cap, dir / "out", Quiet());
  const Capture out = ReadCapture(dir / "out" / "capture.json");
  EXPECT_EQ(out.kind, CaptureKind::kTurntable);
  ASSERT_FALSE(out.images.empty());
  for (const CaptureImage& im : out.images) {
    EXPECT_TRUE(im.light_in_camera.has_value());
    EXPECT_FALSE(im.light_in_object.has_value());
    EXPECT_TRUE(im.turntable_deg.has_value());
  }
}

}  // namespace
}  // namespace ptm
