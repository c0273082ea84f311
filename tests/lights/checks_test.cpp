// The lights stage's self-checks and a person's overrides (docs/lights.md, "Checks" and
// "Overrides"): hints held inside their trust region, a hint the images contradict, too few
// trusted lights (exit 3), --drop, and highlights or lights given by hand in the manifest.
#include "lights/checks.h"

#include <gtest/gtest.h>

#include <cmath>

#include "capture/base/error.h"
#include "capture/manifest.h"
#include "lights/lights.h"
#include "lights/lights_io.h"
#include "lights/sphere_model.h"
#include "tests/lights/lights_test_util.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

const char* kSpiral =
    R"({"type": "spiral", "count": 16, "min_elevation_deg": 15, "max_elevation_deg": 75})";
const char* kSphere = R"({"center_px": [60, 45], "radius_px": 30})";
const Eigen::Vector3d kTrue(60, 45, 30);
// lights_test.cpp's accuracy on this scene with the true hint: 0.1 degrees mean.
constexpr double kMeanDeg = 0.1;
// The default trust region of a 30 px sphere: max(2 px, 2% of 30).
constexpr double kTrustPx = 2;

LightsResult Find(const fs::path& capture, LightsOptions o) {
  o.quiet = true;
  return FindLights(ReadCapture(capture), o);
}

bool AnyWarningHas(const LightsResult& r, const std::string& text) {
  for (const std::string& w : r.summary.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(LightsChecks, AHintIsMovedOnlyInsideItsTrustRegion) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kSphere));
  const auto truth = test::TruthLights(dir / "sim");
  // 1.5 px off: inside the default region, so the rim moves the circle to the truth.
  LightsOptions near;
  near.spheres = {kTrue + Eigen::Vector3d(1.5, 0, 0)};
  const LightsResult a = Find(cap, near);
  EXPECT_FALSE(a.spheres[0].at_trust_edge);
  EXPECT_NEAR(a.spheres[0].geom.x(), kTrue.x(), 0.05);
  EXPECT_EQ(a.summary.ok, 16);
  EXPECT_LT(test::LightErrors(a, truth).mean, kMeanDeg);
  // 3.5 px off: the rim wants 1.5 px more than the region allows; held at its edge, with a
  // warning that names the sphere and the move.
  LightsOptions far = near;
  far.spheres = {kTrue + Eigen::Vector3d(3.5, 0, 0)};
  const LightsResult b = Find(cap, far);
  EXPECT_TRUE(b.spheres[0].at_trust_edge);
  EXPECT_NEAR(b.spheres[0].geom.x(), kTrue.x() + 3.5 - kTrustPx, 1e-6);
  EXPECT_TRUE(AnyWarningHas(b, "trust region")) << testing::PrintToString(b.summary.warnings);
  // The same hint given as rough as it is: the rim is free to take it to the truth.
  far.hint_tolerance_px = 5;
  const LightsResult c = Find(cap, far);
  EXPECT_FALSE(c.spheres[0].at_trust_edge);
  EXPECT_NEAR(c.spheres[0].geom.x(), kTrue.x(), 0.05);
  EXPECT_LT(test::LightErrors(c, truth).mean, kMeanDeg);
}

// Lights from a circle held 1.5 px from the rim would be off by up to 2 * 1.5 / 30 rad = 5.7
// degrees: the hint and the images disagree, so nothing from that sphere is ok.
TEST(LightsChecks, AHintTheImagesContradictGivesNoOkLight) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kSphere));
  LightsOptions o;
  o.spheres = {kTrue + Eigen::Vector3d(3.5, 0, 0)};
  const LightsResult r = Find(cap, o);
  EXPECT_TRUE(r.spheres[0].suspect);
  EXPECT_NE(r.spheres[0].reason.find("beyond the hint's trust region"), std::string::npos)
      << r.spheres[0].reason;
  EXPECT_EQ(r.summary.ok, 0);
  EXPECT_EQ(r.summary.suspect, 16);
}

TEST(LightsChecks, TooFewTrustedLightsExitThreeWithTheFilesToLookAt) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kSphere));
  const fs::path out = dir / "lights";
  const test::CommandResult r =
      test::RunCommand(std::string(PTM_BINARY) + " lights " + cap.string() + " -o " + out.string() +
                       " --sphere 63.5,45,30");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("0 ok, 16 suspect"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("only 0 of 16 images"), std::string::npos) << r.output;
  const LightsFile file = ReadLightsJson(out / "lights.json");
  ASSERT_EQ(file.images.size(), 16u);
  EXPECT_EQ(file.images[0].status, LightStatus::kSuspect);
  EXPECT_FALSE(file.images[0].reason.empty());
  EXPECT_TRUE(fs::exists(out / "overlays" / "contact_sheet.png"));
  // Asked to keep them, they are written (and the exit code still says they are suspect).
  const test::CommandResult kept = test::RunCommand(
      std::string(PTM_BINARY) + " lights " + cap.string() + " -o " + (dir / "kept").string() +
      " --sphere 63.5,45,30 --keep-flagged --min-ok-fraction 0 -q");
  EXPECT_EQ(kept.code, 0) << kept.output;
  EXPECT_EQ(ReadCapture(dir / "kept" / "capture.json").images.size(), 16u);
  // Bad override values are usage errors.
  for (const char* bad : {"--sphere 60,45", "--sphere 60,45,-3", "--hint-tolerance 5px",
                          "--hint-tolerance 0", "--drop nosuch.png"}) {
    const test::CommandResult u =
        test::RunCommand(std::string(PTM_BINARY) + " lights " + cap.string() + " -o " +
                         (dir / "u").string() + " -q " + bad);
    EXPECT_EQ(u.code, 1) << bad << "\n" << u.output;
  }
}

TEST(LightsChecks, DropLeavesAnImageOut) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kSphere));
  LightsOptions o;
  o.drop = {"img_003.png", "img_007.png"};
  const LightsResult r = Find(cap, o);
  ASSERT_EQ(r.images.size(), 14u);
  EXPECT_EQ(r.summary.dropped, 2);
  for (const ImageLight& im : r.images)
    EXPECT_TRUE(im.path.filename() != "img_003.png" && im.path.filename() != "img_007.png");
  o.drop = {"img_999.png"};
  EXPECT_THROW(Find(cap, o), UsageError);
}

// A person's highlight (highlight_px) and a person's light (light_by_hand) in the manifest:
// taken as given, status ok, marked by hand; a highlight on no sphere is an input error.
TEST(LightsChecks, HighlightsAndLightsByHand) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, kSphere));
  const auto truth = test::TruthLights(dir / "sim");
  Capture c = ReadCapture(cap);
  const Eigen::Vector3d light2 = truth.at("img_002.png");
  c.images[2].highlight_px = lights::HighlightPixel(lights::CameraModel{}, kTrue, light2);
  const Eigen::Vector3d given(0.3, 0.2, 0.9);
  c.images[5].light_in_camera = given;
  c.images[5].light_by_hand = true;
  WriteCapture(dir / "hand.json", c);
  LightsOptions o;
  o.quiet = true;
  const LightsResult r = FindLights(ReadCapture(dir / "hand.json"), o);
  EXPECT_EQ(r.images[2].status, LightStatus::kOk);
  EXPECT_TRUE(r.images[2].by_hand);
  // The exact highlight of the true light, through the fitted circle: the closed form's
  // mirror reflection, off only by the circle's own error (hundredths of a pixel).
  EXPECT_LT(test::AngleDeg(r.images[2].light_in_camera, light2), kMeanDeg);
  EXPECT_TRUE(r.images[5].by_hand);
  EXPECT_EQ(r.images[5].status, LightStatus::kOk);
  EXPECT_LT(test::AngleDeg(r.images[5].light_in_camera, given), 1e-12);
  EXPECT_EQ(r.summary.by_hand, 2);
  c.images[2].highlight_px = Eigen::Vector2d(5, 5);  // On the background.
  WriteCapture(dir / "off.json", c);
  EXPECT_THROW(FindLights(ReadCapture(dir / "off.json"), o), InputError);
}

// A chrome ball (radius 20) on a dark disc (radius 30) beside a glossy ball.
std::string BackdropScene() {
  return R"({"format": "ptmkit-scene",
    "format_version": 1, "image": {"width": 200, "height": 120}, "seed": 4,
    "albedo": {"color": [0.5, 0.5, 0.5]}, "lights": )" +
         std::string(kSpiral) + R"(,
    "spheres": [{"center_px": [50, 60], "radius_px": 25},
                {"center_px": [150, 60], "radius_px": 20, "material": "chrome",
                 "backdrop": {"radius_px": 30, "color": [0.004, 0.004, 0.004]}}],
    "environment": {"windows": [{"direction": [-0.4, 0.5, 0.7681146]}]}})";
}

// Two spheres are two estimates of each lamp. Here the disc is taken for the chrome ball (as
// detection does: its edge is the stronger circle, docs/lights.md): its lights are off by 10-20
// degrees, the glossy ball's are right, and no lamp position explains the difference, so the
// images are suspect rather than ok with a wrong or averaged light. Both ways: detected, and
// the disc given as the circle.
TEST(LightsChecks, SpheresThatDisagreeMakeTheirImagesSuspect) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), BackdropScene());
  const auto truth = test::TruthLights(dir / "sim");
  LightsOptions detect, hinted;
  detect.detect = true;
  hinted.spheres = {{50, 60, 25}, {150, 60, 30}};
  for (const LightsOptions& o : {detect, hinted}) {
    const LightsResult r = Find(cap, o);
    int disagree = 0;
    for (const ImageLight& im : r.images) {
      disagree += im.reason.find("spheres disagree") != std::string::npos;
      if (im.status == LightStatus::kOk) {
        EXPECT_LT(test::AngleDeg(im.light_in_camera, truth.at(im.path.filename().string())), 5)
            << im.path.filename();
      }
    }
    bool disc_taken = false;
    for (const SphereFit& f : r.spheres) disc_taken |= std::abs(f.geom.z() - 30) < 2;
    ASSERT_TRUE(disc_taken) << "the scene no longer tests the check";
    EXPECT_GE(disagree, 12);
  }
}

// The rim-share check on a fit built by hand (closed form, orthographic): an outline on a
// quarter of its rays or fewer makes the sphere and every light from it suspect. A disc of
// radius 30 at (50, 50); three highlights inside it. (Several lights from behind do not: a
// capture lit from behind half the time has a right sphere, LightsCases.LampBehind...)
TEST(LightsChecks, AnOutlineOnAnArcMakesTheSphereSuspect) {
  lights::SphereWork work;
  work.crop = cv::Rect(0, 0, 100, 100);
  work.obs.resize(3);
  const auto fit_with = [](int points) {
    SphereFit fit;
    fit.geom = Eigen::Vector3d(50, 50, 30);
    fit.composite = "median";
    fit.edge_points = points;
    fit.edge_rays = 188;  // 2 pi 30.
    return fit;
  };
  const auto some_lights = [&]() {
    std::vector<SphereLight> lights(3);
    for (size_t i = 0; i < lights.size(); ++i) {
      SphereLight& l = lights[i];
      l.status = LightStatus::kOk;
      l.has_direction = true;
      l.centroid_px = Eigen::Vector2d(45 + 5.0 * i, 50);
      l.direction = l.direction_closed = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
      work.obs[i].best.radius_px = 3;
    }
    return lights;
  };
  const lights::CameraModel camera;
  const LightsOptions o;
  SphereFit good = fit_with(150);
  std::vector<SphereLight> fine = some_lights();
  lights::CheckSphere(work, camera, o, false, &good, &fine);
  EXPECT_FALSE(good.suspect) << good.reason;
  for (const SphereLight& l : fine) EXPECT_EQ(l.status, LightStatus::kOk) << l.reason;
  SphereFit arc = fit_with(40);  // 21% of the rays.
  std::vector<SphereLight> from_arc = some_lights();
  lights::CheckSphere(work, camera, o, false, &arc, &from_arc);
  EXPECT_TRUE(arc.suspect);
  EXPECT_NE(arc.reason.find("rim shows on only 21%"), std::string::npos) << arc.reason;
  for (const SphereLight& l : from_arc) EXPECT_EQ(l.status, LightStatus::kSuspect);
}

}  // namespace
}  // namespace ptm
