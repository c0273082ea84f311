// Hard cases of the lights stage on synthetic spheres (lights/synthetic.h renders what the
// simulator does not): a highlight at the very rim (lamps far behind the sphere) and a sphere
// entirely in shadow in some or all photographs. Each must end in a finite direction, a flag,
// or a specific error; never a NaN, never a crash.
//
// (Highlights 4-7 px from the rim, a sphere partly in shadow and grazing lamps are in
// tests/lights/cases_test.cpp and lights_test.cpp.)
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "capture/base/error.h"
#include "capture/manifest.h"
#include "lights/lights.h"
#include "lights/synthetic.h"
#include "tests/hard_cases/hard_cases_util.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using hard::FromAzEl;
using lights::SyntheticLight;
using lights::SyntheticScene;
using lights::SyntheticSphere;

// The ordinary lamps of these captures are found as in tests/lights: 0.3 degrees worst.
constexpr double kOrdinaryDeg = 0.3;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
}

// One 8-bit photograph per entry, each with its own scene (so the shadow can differ per image),
// and a manifest with the sphere as a hint.
fs::path WriteCapture(const fs::path& dir, const std::vector<SyntheticScene>& scenes,
                      const std::vector<Eigen::Vector3d>& lights) {
  fs::create_directories(dir / "images");
  Capture capture;
  for (size_t i = 0; i < lights.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "img_%03zu.png", i);
    const cv::Mat linear =
        lights::RenderSynthetic(scenes[i], {SyntheticLight{lights[i], std::nullopt, 1}});
    cv::imwrite((dir / "images" / name).string(), lights::QuantiseTo8Bit(linear));
    capture.images.emplace_back().path = fs::absolute(dir / "images" / name);
  }
  for (const SyntheticSphere& s : scenes[0].spheres)
    capture.spheres.push_back({s.center_px, s.radius_px});
  // The PNGs hold linear light; untagged 8-bit photographs are read as sRGB (as
  // WriteSyntheticCapture, this writer states it: read as sRGB, the lobe's toe and tail change
  // shape and the ordinary lamps come out 0.3-0.7 deg off).
  capture.encoding = Encoding::Linear("stated: the synthetic spheres are rendered in linear light");
  ptm::WriteCapture(dir / "capture.json", capture);
  return dir / "capture.json";
}

SyntheticScene OneSphere() {
  SyntheticScene s;
  s.width = 100, s.height = 80;
  s.spheres.push_back(SyntheticSphere{{50, 40}, 25});
  return s;
}

LightsOptions Quiet() {
  LightsOptions o;
  o.quiet = true;
  o.overlays = false;
  return o;
}

// Every image's outcome is usable: a finite unit direction with a finite uncertainty, or a
// flag without a direction.
void ExpectUsable(const LightsResult& r) {
  for (const ImageLight& im : r.images) {
    if (!im.has_direction) {
      EXPECT_NE(im.status, LightStatus::kOk) << im.path;
      continue;
    }
    ASSERT_TRUE(im.light_in_camera.allFinite()) << im.path;
    EXPECT_NEAR(im.light_in_camera.norm(), 1, 1e-9) << im.path;
    EXPECT_TRUE(std::isfinite(im.uncertainty_deg)) << im.path;
  }
}

// Lamps 150 to 178 degrees from the view axis (far behind the sphere): the mirror point lies at
// sin(theta / 2) of the radius, 0.85 px to 0.0004 px from the rim of a 25 px sphere, where the
// lobe is foreshortened to nothing. Among 16 ordinary lamps, which must stay right.
TEST(LightsHardCases, HighlightAtTheRim) {
  test::TempDir dir;
  std::vector<Eigen::Vector3d> lights;
  for (int i = 0; i < 16; ++i) lights.push_back(FromAzEl(i * 137.5, 20 + 3.5 * i));
  const std::vector<double> behind_deg = {150, 160, 170, 178};
  for (size_t k = 0; k < behind_deg.size(); ++k) {
    const double theta = behind_deg[k] * std::numbers::pi / 180,
                 az = 0.7 + 1.6 * static_cast<double>(k);
    lights.emplace_back(std::sin(theta) * std::cos(az), std::sin(theta) * std::sin(az),
                        std::cos(theta));
  }
  const LightsResult r =
      FindLights(ReadCapture(WriteCapture(
                     dir.path(), std::vector<SyntheticScene>(lights.size(), OneSphere()), lights)),
                 Quiet());
  ExpectUsable(r);
  for (int i = 0; i < 16; ++i) {
    ASSERT_EQ(r.images[i].status, LightStatus::kOk) << i;
    EXPECT_LT(AngleDeg(r.images[i].light_in_camera, lights[i]), kOrdinaryDeg) << i;
  }
  for (size_t k = 0; k < behind_deg.size(); ++k) {
    const ImageLight& im = r.images[16 + k];
    std::printf("  lamp %.0f deg behind: %s, error %.2f deg, uncertainty %.2f deg\n", behind_deg[k],
                ToString(im.status).c_str(),
                im.has_direction ? AngleDeg(im.light_in_camera, lights[16 + k]) : NAN,
                im.uncertainty_deg);
    // A rim highlight given a direction must be right to within the rim's geometry: the
    // direction moves 2 degrees per degree of normal, and a tenth of a pixel at the rim of a
    // 25 px sphere is several degrees of normal. 20 degrees says "the lamp is behind, at about
    // this azimuth", which is what a rim highlight can say.
    if (im.has_direction) {
      EXPECT_LT(AngleDeg(im.light_in_camera, lights[16 + k]), 20) << k;
    }
  }
}

// The sphere in shadow: photographs 0-3 with the whole scene at 5% of the light (the lamp
// blocked), photographs 4-5 black. They must be flagged, the others found as usual, and a
// capture that is black throughout is an error that says what is wrong.
TEST(LightsHardCases, SphereInShadow) {
  test::TempDir dir;
  std::vector<Eigen::Vector3d> lights;
  for (int i = 0; i < 18; ++i) lights.push_back(FromAzEl(i * 137.5, 25 + 3 * i));
  std::vector<SyntheticScene> scenes(lights.size(), OneSphere());
  for (int i = 0; i < 6; ++i) {
    scenes[i].shadow = {1e-9, 0, 1};  // a x + b y + c > 0 everywhere: all in shadow.
    scenes[i].shadow_factor = i < 4 ? 0.05 : 0;
  }
  const LightsResult r =
      FindLights(ReadCapture(WriteCapture(dir / "some", scenes, lights)), Quiet());
  ExpectUsable(r);
  for (int i = 0; i < 6; ++i) EXPECT_NE(r.images[i].status, LightStatus::kOk) << i;
  for (int i = 4; i < 6; ++i) EXPECT_FALSE(r.images[i].has_direction) << i;
  for (size_t i = 6; i < lights.size(); ++i) {
    ASSERT_EQ(r.images[i].status, LightStatus::kOk) << i;
    EXPECT_LT(AngleDeg(r.images[i].light_in_camera, lights[i]), kOrdinaryDeg) << i;
  }

  for (SyntheticScene& s : scenes) s.shadow = {1e-9, 0, 1}, s.shadow_factor = 0;
  const fs::path black = WriteCapture(dir / "all", scenes, lights);
  try {
    RunLights(black, dir / "out", Quiet(), nullptr);
    FAIL() << "a black capture gave lights";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(black.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no highlight"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace ptm
