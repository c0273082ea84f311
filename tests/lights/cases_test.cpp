// The hard cases on spheres rendered by ptm::lights::RenderSynthetic (what the simulator does
// not draw): a sphere partly in shadow, a saturated plateau that is not the highlight, two
// highlights at once, a lamp behind the sphere (highlight close to the rim), a perspective
// camera, and two spheres under near lights; plus the closed-form pieces on exact data.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "capture/manifest.h"
#include "lights/lights.h"
#include "lights/outline.h"
#include "lights/sphere_model.h"
#include "lights/synthetic.h"
#include "lights/triangulate.h"
#include "tests/lights/lights_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using lights::SyntheticBlob;
using lights::SyntheticLight;
using lights::SyntheticScene;
using lights::SyntheticSphere;

// As in lights_test.cpp: 0.1 degrees mean (a 0.03 px error at radius 30), 0.3 worst.
constexpr double kMeanDeg = 0.1;
constexpr double kWorstDeg = 0.3;
// Exact arithmetic (closed forms on exact inputs), with room for rounding.
constexpr double kExact = 1e-9;

std::vector<Eigen::Vector3d> Spiral(int count, double min_el = 15, double max_el = 75,
                                    double az0 = 0) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < count; ++i) {
    const double z =
        std::sin((min_el + (max_el - min_el) * (i + 0.5) / count) * std::numbers::pi / 180);
    const double az = az0 + i * 137.50776405 * std::numbers::pi / 180, r = std::sqrt(1 - z * z);
    v.emplace_back(r * std::cos(az), r * std::sin(az), z);
  }
  return v;
}

std::vector<std::vector<SyntheticLight>> OneEach(const std::vector<Eigen::Vector3d>& dirs) {
  std::vector<std::vector<SyntheticLight>> lights;
  for (const Eigen::Vector3d& d : dirs) lights.push_back({SyntheticLight{d, std::nullopt, 1}});
  return lights;
}

SyntheticScene OneSphere() {
  SyntheticScene s;
  s.width = 120, s.height = 90;
  s.spheres.push_back(SyntheticSphere{{60, 45}, 30});
  return s;
}

LightsResult FindFrom(const fs::path& cap, LightsOptions o = {}) {
  o.quiet = true;
  return FindLights(ReadCapture(cap), o);
}

// Where light d's highlight falls on the sphere (orthographic).
Eigen::Vector2d HighlightOf(const SyntheticSphere& s, const Eigen::Vector3d& d) {
  return lights::HighlightPixel(lights::CameraModel{},
                                {s.center_px.x(), s.center_px.y(), s.radius_px}, d);
}

// Everything right of column 68 (the sphere's right third, and the background there) gets 5%
// of the light. Highlights there are found but far dimmer than the rest: shadowed, never ok.
TEST(LightsCases, SpherePartlyInShadow) {
  test::LightsTempDir dir;
  SyntheticScene scene = OneSphere();
  scene.shadow = {1, 0, -68};
  const auto dirs = Spiral(24);
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), scene, OneEach(dirs), {}, true));
  EXPECT_NEAR(r.spheres[0].geom.z(), 30, 0.1);
  int lit = 0, shadowed = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const double x = HighlightOf(scene.spheres[0], dirs[i]).x();
    const ImageLight& im = r.images[i];
    if (x > 70) {
      EXPECT_NE(im.status, LightStatus::kOk) << i;
      shadowed += im.status == LightStatus::kShadowed;
    } else if (x < 66) {
      ASSERT_EQ(im.status, LightStatus::kOk) << i;
      EXPECT_LT(test::AngleDeg(im.light_in_camera, dirs[i]), kWorstDeg) << i;
      ++lit;
    }
  }
  EXPECT_GE(lit, 12);
  EXPECT_GE(shadowed, 3);
}

// A saturated disc (radius 7 px, 6% of the sphere) opposite the highlight in every image, and a
// static saturated dot near the rim: neither is taken for the highlight.
TEST(LightsCases, SaturatedPlateauIsNotTakenForTheHighlight) {
  test::LightsTempDir dir;
  const SyntheticScene scene = OneSphere();
  const auto dirs = Spiral(24);
  std::vector<std::vector<SyntheticBlob>> blobs;
  for (const Eigen::Vector3d& d : dirs) {
    Eigen::Vector2d away = HighlightOf(scene.spheres[0], d) - scene.spheres[0].center_px;
    away = away.norm() > 1 ? Eigen::Vector2d(-away.normalized()) : Eigen::Vector2d(1, 0);
    blobs.push_back({SyntheticBlob{scene.spheres[0].center_px + 15 * away, 7, 2.0},
                     SyntheticBlob{{36, 45}, 3, 2.0}});
  }
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), scene, OneEach(dirs), blobs, true));
  EXPECT_EQ(r.summary.ok, 24);
  double mean = 0, worst = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const double e = test::AngleDeg(r.images[i].light_in_camera, dirs[i]);
    mean += e / 24, worst = std::max(worst, e);
  }
  EXPECT_LT(mean, kMeanDeg);
  EXPECT_LT(worst, kWorstDeg);
}

// An overexposed highlight (lobe strength 4: a saturated core about 3 px across): saturated
// pixels only bound the lobe model from below, so the centre still comes out right.
TEST(LightsCases, SaturatedHighlightCore) {
  test::LightsTempDir dir;
  SyntheticScene scene = OneSphere();
  scene.spheres[0].strength = 4;
  const auto dirs = Spiral(16);
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), scene, OneEach(dirs), {}, true));
  double mean = 0, worst = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    ASSERT_EQ(r.images[i].status, LightStatus::kOk) << i << " " << r.images[i].reason;
    EXPECT_GE(r.images[i].spheres[0].saturated_px, 3) << i;
    const double e = test::AngleDeg(r.images[i].light_in_camera, dirs[i]);
    mean += e / 16, worst = std::max(worst, e);
  }
  EXPECT_LT(mean, kMeanDeg);
  EXPECT_LT(worst, kWorstDeg);
}

// Two lamps on at once in the first four images: two equal highlights, ambiguous; the rest ok.
TEST(LightsCases, TwoHighlightsAreAmbiguous) {
  test::LightsTempDir dir;
  const auto dirs = Spiral(16);
  auto lights = OneEach(dirs);
  for (int i = 0; i < 4; ++i)
    lights[static_cast<size_t>(i)].push_back(
        SyntheticLight{dirs[static_cast<size_t>(i + 8)], std::nullopt, 1});
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), OneSphere(), lights, {}, true));
  for (int i = 0; i < 16; ++i)
    EXPECT_EQ(r.images[static_cast<size_t>(i)].status,
              i < 4 ? LightStatus::kAmbiguous : LightStatus::kOk)
        << i;
  EXPECT_EQ(r.summary.ambiguous, 4);
}

// Lamps 10-30 degrees behind the sphere's equator: the highlight lies at 0.77-0.87 of the
// radius, 4-7 px from the rim, foreshortened to half its width. (With ordinary lamps in the
// set too: lamps from behind leave the background, and so the rim, dark.) Looser: twice the
// tolerances, for the foreshortening. Such lights are suspect unless --allow-behind.
TEST(LightsCases, LampBehindPutsTheHighlightNextToTheRim) {
  test::LightsTempDir dir;
  std::vector<Eigen::Vector3d> dirs;
  for (int i = 0; i < 12; ++i) {
    const double el = -(10 + 20.0 * (i % 3) / 2) * std::numbers::pi / 180,
                 az = i * 30 * std::numbers::pi / 180;
    dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  }
  for (const Eigen::Vector3d& d : Spiral(12)) dirs.push_back(d);
  const fs::path capture =
      lights::WriteSyntheticCapture(dir.path(), OneSphere(), OneEach(dirs), {}, true);
  // By default a light behind the object's plane is suspect (it lights nothing the camera
  // sees); the others stay ok.
  const LightsResult flagged = FindFrom(capture);
  for (size_t i = 0; i < dirs.size(); ++i)
    EXPECT_EQ(flagged.images[i].status, i < 12 ? LightStatus::kSuspect : LightStatus::kOk)
        << i << " " << flagged.images[i].reason;
  EXPECT_NE(flagged.images[0].reason.find("points away from the camera"), std::string::npos)
      << flagged.images[0].reason;
  LightsOptions back_lit;
  back_lit.allow_behind = true;
  const LightsResult r = FindFrom(capture, back_lit);
  double mean = 0, worst = 0;
  for (size_t i = 0; i < 12; ++i) {
    ASSERT_EQ(r.images[i].status, LightStatus::kOk) << i << " " << r.images[i].reason;
    const double e = test::AngleDeg(r.images[i].light_in_camera, dirs[i]);
    mean += e / 12, worst = std::max(worst, e);
  }
  EXPECT_LT(mean, 2 * kMeanDeg);
  EXPECT_LT(worst, 2 * kWorstDeg);
}

// A sphere 60 px off the axis of a 300 px lens: the view vector there is 11 degrees off +z, so
// the orthographic model is degrees out while the perspective one (focal_length_px in the
// manifest) is as good as on-axis.
TEST(LightsCases, PerspectiveCameraFromTheManifestsFocalLength) {
  test::LightsTempDir dir;
  SyntheticScene scene;
  scene.width = 200, scene.height = 150, scene.focal_px = 300;
  scene.spheres.push_back(SyntheticSphere{{150, 40}, 25});
  const auto dirs = Spiral(20);
  const fs::path cap = lights::WriteSyntheticCapture(dir.path(), scene, OneEach(dirs), {}, true);
  const LightsResult r = FindFrom(cap);
  EXPECT_DOUBLE_EQ(r.focal_length_px, 300);
  double mean = 0, worst = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    ASSERT_EQ(r.images[i].status, LightStatus::kOk) << i << " " << r.images[i].reason;
    const double e = test::AngleDeg(r.images[i].light_in_camera, dirs[i]);
    mean += e / 20, worst = std::max(worst, e);
  }
  EXPECT_LT(mean, kMeanDeg);
  EXPECT_LT(worst, kWorstDeg);
  Capture ortho = ReadCapture(cap);
  ortho.focal_length_px.reset();
  LightsOptions o;
  o.quiet = true;
  const LightsResult wrong = FindLights(ortho, o);
  double mean_wrong = 0;
  for (size_t i = 0; i < dirs.size(); ++i)
    mean_wrong += test::AngleDeg(wrong.images[i].light_in_camera, dirs[i]) / 20;
  EXPECT_GT(mean_wrong, 2.0);
}

// Two spheres 100 px apart under point lights 250-450 px away: the lights' positions come from
// triangulating the two reflected rays (parallax 12-20 degrees).
TEST(LightsCases, TwoSpheresTriangulateNearLights) {
  test::LightsTempDir dir;
  SyntheticScene scene;
  scene.width = 200, scene.height = 120;
  scene.spheres = {SyntheticSphere{{50, 60}, 25}, SyntheticSphere{{150, 60}, 25}};
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::vector<SyntheticLight>> lights;
  for (int i = 0; i < 10; ++i) {
    const double az = i * 36 * std::numbers::pi / 180, el = (30 + 4 * i) * std::numbers::pi / 180,
                 d = 250 + 20 * i;
    positions.emplace_back(d * std::cos(el) * std::cos(az), d * std::cos(el) * std::sin(az),
                           d * std::sin(el));
    lights.push_back({SyntheticLight{{0, 0, 1}, positions.back(), 1}});
  }
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), scene, lights, {}, true));
  ASSERT_EQ(r.spheres.size(), 2u);
  EXPECT_EQ(r.summary.positions, 10);
  for (size_t i = 0; i < positions.size(); ++i) {
    ASSERT_TRUE(r.images[i].position.has_value()) << i;
    // 1% of the distance: the rays' 0.02-degree errors times a 300-400 px lever over a
    // 15-degree parallax.
    EXPECT_LT((*r.images[i].position - positions[i]).norm(), 0.01 * positions[i].norm()) << i;
    EXPECT_GT(r.images[i].parallax_deg, 10);
  }
}

// Detection keeps both spheres; a --region around one keeps that one, hints or not.
TEST(LightsCases, RegionRestrictsDetection) {
  test::LightsTempDir dir;
  SyntheticScene scene;
  scene.width = 200, scene.height = 120;
  scene.spheres = {SyntheticSphere{{50, 60}, 25}, SyntheticSphere{{150, 60}, 25}};
  const fs::path cap =
      lights::WriteSyntheticCapture(dir.path(), scene, OneEach(Spiral(12)), {}, true);
  LightsOptions o;
  o.detect = true;
  EXPECT_EQ(FindFrom(cap, o).spheres.size(), 2u);
  o.detect = false;
  o.regions = {cv::Rect(100, 0, 100, 120)};
  const LightsResult r = FindFrom(cap, o);
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_NEAR(r.spheres[0].geom.x(), 150, 0.1);
}

// A single photograph: its own median would cancel the highlight, so a grey opening stands in.
TEST(LightsCases, OneImageWithAHint) {
  test::LightsTempDir dir;
  const Eigen::Vector3d d = Eigen::Vector3d(0.4, -0.3, 0.8).normalized();
  const LightsResult r =
      FindFrom(lights::WriteSyntheticCapture(dir.path(), OneSphere(), OneEach({d}), {}, true));
  ASSERT_EQ(r.images[0].status, LightStatus::kOk);
  EXPECT_LT(test::AngleDeg(r.images[0].light_in_camera, d), kWorstDeg);
}

TEST(LightsClosedForms, CircleFitIsExactOnExactPoints) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 7; ++k)
    pts.emplace_back(12.5 + 31.25 * std::cos(0.4 * k), -3.75 + 31.25 * std::sin(0.4 * k));
  const Eigen::Vector3d g = lights::FitCircleAlgebraic(pts);
  EXPECT_NEAR(g.x(), 12.5, kExact);
  EXPECT_NEAR(g.y(), -3.75, kExact);
  EXPECT_NEAR(g.z(), 31.25, kExact);
}

TEST(LightsClosedForms, TriangulationIsExactOnExactRays) {
  const Eigen::Vector3d light(40, -25, 300);
  std::vector<lights::Ray> rays;
  for (const Eigen::Vector3d& o :
       {Eigen::Vector3d(-50, 0, 10), Eigen::Vector3d(50, 5, 12), Eigen::Vector3d(0, 60, 8)})
    rays.push_back({o, (light - o).normalized()});
  const lights::Triangulation t = lights::TriangulateLight(rays, 0.5);
  ASSERT_TRUE(t.ok);
  EXPECT_LT((t.position - light).norm(), kExact * 1e3);
  EXPECT_LT(t.rms, kExact * 1e3);
  // Parallel rays (a distant light) have no position.
  for (lights::Ray& r : rays) r.direction = Eigen::Vector3d(0.1, 0.2, 1).normalized();
  EXPECT_FALSE(lights::TriangulateLight(rays, 0.5).ok);
}

// The highlight pixel of a light and the mirror direction at that pixel invert each other, in
// both camera models.
TEST(LightsClosedForms, MirrorDirectionAndHighlightPixelInvertEachOther) {
  for (const double focal : {0.0, 400.0}) {
    lights::CameraModel cam;
    cam.focal_px = focal;
    cam.principal_px = {99.5, 74.5};
    const Eigen::Vector3d geom(150, 40, 25);
    for (const Eigen::Vector3d& l : Spiral(10, 5, 85)) {
      const Eigen::Vector2d px = lights::HighlightPixel(cam, geom, l);
      EXPECT_LT(test::AngleDeg(lights::MirrorDirection(cam, geom, px), l), 1e-6) << focal;
    }
  }
}

}  // namespace
}  // namespace ptm
