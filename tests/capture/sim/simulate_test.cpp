// The simulator: each effect against its closed form on the smallest scene that shows it, the
// frames (y up the image, CCW turntable, light_in_object = R(-angle) light_in_camera), the
// output formats, and the scene reader's errors.
#include "capture/sim/simulate.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "capture/sim/shadow.h"
#include "tests/capture/sim/simulate_helpers.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

using namespace sim_test;  // TempDir, Scene, RunScene, ReadRgb, At, tolerances.

const char* kThreeLights =
    R"({"type": "list", "directions": [[0, 0, 1], [0.6, 0, 0.8], [-0.3, 0.4, 0.866]]})";

TEST(Simulate, FlatSurfaceRendersAlbedoTimesCosineExactly) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          kThreeLights,
          R"("albedo": {"color": [0.6, 0.4, 0.2]}, "output": {"format": "png", "bit_depth": 16})"));
  const std::vector<LpEntry> lights = ReadLp(dir / "out/truth/lights_camera.lp");
  ASSERT_EQ(lights.size(), 3u);
  const Eigen::Vector3d albedo(0.6, 0.4, 0.2);
  for (const LpEntry& light : lights) {
    cv::Mat rgb = ReadRgb(dir / "out/images" / light.name);
    for (int r = 0; r < rgb.rows; r += 7)
      for (int c = 0; c < rgb.cols; c += 5)
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(At(rgb, r, c)[k], albedo[k] * light.direction.z(), kHalf16 + kFloat)
              << light.name;
  }
}

TEST(Simulate, TiltedPlaneTruthNormalMatchesItsSlope) {
  TempDir dir;
  // slope = (dh/dx, dh/dy) with y up the image, so n ~ (-0.2, 0.1, 1).
  RunScene(dir, Scene(kThreeLights,
                      R"("surface": {"features": [{"type": "plane", "slope": [0.2, -0.1]}]})"));
  const Eigen::Vector3d expected = Eigen::Vector3d(-0.2, 0.1, 1).normalized();
  cv::Mat normals = ReadRgb(dir / "out/truth/normals.exr");
  for (int r = 0; r < normals.rows; r += 6)
    for (int c = 0; c < normals.cols; c += 6)
      EXPECT_LT((At(normals, r, c) - expected).norm(), kFloat);
  cv::Mat png = ReadRgb(dir / "out/truth/normals.png");
  EXPECT_LT((At(png, 10, 10) - (expected.array() + 1).matrix() / 2).norm(), 2 * kHalf8);
}

TEST(Simulate, BumpNormalsPointUpTheImageAboveItsCentre) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          kThreeLights,
          R"("surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 6, "height_px": 5}]})"));
  cv::Mat normals = ReadRgb(dir / "out/truth/normals.exr");
  EXPECT_GT(At(normals, 18, 32).y(), 0.1);  // Rows above the centre face up the image (+y).
  EXPECT_LT(At(normals, 30, 32).y(), -0.1);
  EXPECT_GT(At(normals, 24, 38).x(), 0.1);  // Right of the centre faces +x.
  EXPECT_NEAR(At(normals, 24, 32).z(), 1, kFloat);
}

TEST(Simulate, BumpImagesObeyLambertianShadingOfTheTruthNormals) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          R"({"type": "spiral", "count": 6, "min_elevation_deg": 20, "max_elevation_deg": 70})",
          R"("surface": {"features": [{"type": "bump", "center_px": [30, 22], "sigma_px": 7, "height_px": 6}]},
                    "albedo": {"color": [0.5, 0.6, 0.7], "noise": {"amplitude": 0.1, "scale_px": 10}})"));
  cv::Mat normals = ReadRgb(dir / "out/truth/normals.exr");
  cv::Mat albedo = ReadRgb(dir / "out/truth/albedo.png");
  // 8-bit photographs against a 16-bit albedo and float normals.
  const double tolerance = kHalf8 + kHalf16 + kFloat;
  for (const LpEntry& light : ReadLp(dir / "out/truth/lights_object.lp")) {
    cv::Mat rgb = ReadRgb(dir / "out/images" / light.name);
    for (int r = 2; r < rgb.rows; r += 4) {
      for (int c = 2; c < rgb.cols; c += 4) {
        double shade = std::max(0.0, At(normals, r, c).dot(light.direction));
        for (int k = 0; k < 3; ++k)
          ASSERT_NEAR(At(rgb, r, c)[k], At(albedo, r, c)[k] * shade, tolerance);
      }
    }
  }
}

// A ridge along column 32, 8 px high, lit from +x at 20 degrees: its shadow reaches
// 8 / tan(20 deg) ~ 22 px toward -x.
std::string RidgeScene(bool shadows) {
  return Scene(
      R"({"type": "list", "directions": [[0.9396926, 0, 0.3420201]]})",
      std::string(R"("surface": {"features": [{"type": "ridge", "points_px": [[32, -10], [32, 58]],
                   "sigma_px": 1.5, "height_px": 8}]}, "albedo": {"color": [0.8, 0.8, 0.8]})") +
          (shadows ? R"(, "shadows": {})" : ""));
}

TEST(Simulate, CastShadowsDarkenTheFarSideOfARidgeOnlyWhenNamed) {
  TempDir dir;
  RunScene(dir, RidgeScene(false), "plain");
  RunScene(dir, RidgeScene(true), "shadowed");
  cv::Mat plain = ReadRgb(dir / "plain/images/img_000.png");
  cv::Mat shadowed = ReadRgb(dir / "shadowed/images/img_000.png");
  const double flat = 0.8 * 0.3420201;
  EXPECT_NEAR(At(plain, 24, 24).x(), flat, kHalf8 + kFloat);  // Far side, unshadowed: flat shading.
  EXPECT_LT(At(shadowed, 24, 24).x(), kHalf8 * 2);            // Far side, in the shadow.
  EXPECT_LT(At(shadowed, 24, 14).x(), kHalf8 * 2);
  EXPECT_NEAR(At(shadowed, 24, 4).x(), flat, kHalf8 + kFloat);   // Past the shadow's end.
  EXPECT_NEAR(At(shadowed, 24, 44).x(), flat, kHalf8 + kFloat);  // The lit side is untouched.
  EXPECT_EQ(At(plain, 24, 44), At(shadowed, 24, 44));
}

TEST(Simulate, TurntableFirstImageIsUnturnedAndLightsTurnIntoTheObjectFrame) {
  TempDir dir;
  // A bright dot 12 px right of the centre on a dark object; the disc around the centre turns.
  RunScene(
      dir,
      Scene(
          R"({"type": "list", "directions": [[0, 0, 1], [0.5, 0.2, 0.84], [-0.3, 0.5, 0.81]]})",
          R"("albedo": {"color": [0.2, 0.2, 0.2], "regions": [{"shape": "disc", "center_px": [44, 24],
                    "radius_px": 3, "color": [1, 1, 1]}]},
                    "turntable": {"center_px": [32, 24], "angles_deg": [0, 90, 30], "surround_radius_px": 20,
                                  "surround_albedo": [0.05, 0.05, 0.05]})"));
  const Capture capture = ReadCapture(dir / "out/capture.json");
  EXPECT_EQ(capture.kind, CaptureKind::kTurntable);
  ASSERT_EQ(capture.images.size(), 3u);
  EXPECT_EQ(*capture.images[0].turntable_deg, 0);
  const std::vector<LpEntry> object = ReadLp(dir / "out/truth/lights_object.lp");
  for (size_t i = 0; i < 3; ++i) {
    const CaptureImage& image = capture.images[i];
    ASSERT_TRUE(image.light_in_camera && image.turntable_deg);
    EXPECT_FALSE(image.light_in_object);  // The fit gets it from `ptm register`.
    const double a = *image.turntable_deg * std::numbers::pi / 180;
    const Eigen::Vector3d l = *image.light_in_camera;
    const Eigen::Vector3d expected(std::cos(a) * l.x() + std::sin(a) * l.y(),
                                   -std::sin(a) * l.x() + std::cos(a) * l.y(), l.z());  // R(-a) l.
    EXPECT_LT((object[i].direction - expected).norm(), 1e-12) << i;
  }
  cv::Mat first = ReadRgb(capture.images[0].path), turned = ReadRgb(capture.images[1].path);
  EXPECT_GT(At(first, 24, 44).x(), 0.9);  // Unturned: the dot where the albedo put it.
  EXPECT_LT(At(turned, 24, 44).x(), 0.3);
  EXPECT_GT(At(turned, 12, 32).x(), 0.7);  // 90 degrees CCW: 12 px up the image (row 12).
  // The surround does not turn and stays lit by the camera-frame light.
  EXPECT_NEAR(At(turned, 2, 2).x(), 0.05 * capture.images[1].light_in_camera->z(), kHalf8 + kFloat);
  cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(24, 32), 255);
  EXPECT_EQ(mask.at<uint8_t>(2, 2), 0);
  EXPECT_TRUE(fs::exists(dir / "out/truth/turntable.json"));
}

TEST(Simulate, ExposureClipsEachChannelAtFullScale) {
  TempDir dir;
  RunScene(dir,
           Scene(kThreeLights, R"("albedo": {"color": [0.9, 0.5, 0.1]}, "exposure": {"gain": 1.5},
                                  "specular": {"strength": 0.1, "exponent": 20},
                                  "surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 6, "height_px": 6}]},
                                  "output": {"format": "exr"})"));
  double peak = 0;
  for (int i = 0; i < 3; ++i) {
    cv::Mat rgb = ReadRgb(dir / "out/images" / ("img_00" + std::to_string(i) + ".exr"));
    double lo, hi;
    cv::minMaxLoc(rgb.reshape(1), &lo, &hi);
    EXPECT_LE(hi, 1.0);
    EXPECT_GE(lo, 0.0);
    peak = std::max(peak, hi);
  }
  EXPECT_EQ(peak, 1.0);
  // On the flat corner under the second light: red clips, green and blue go on unclipped.
  cv::Mat rgb = ReadRgb(dir / "out/images/img_001.exr");
  const Eigen::Vector3d h = (Eigen::Vector3d(0.6, 0, 0.8) + Eigen::Vector3d::UnitZ()).normalized();
  const double spec = 0.1 * std::pow(h.z(), 20);
  const Eigen::Vector3d corner = At(rgb, 1, 1);
  EXPECT_EQ(corner.x(), 1.0);
  EXPECT_NEAR(corner.y(), 1.5 * (0.5 * 0.8 + spec), 1e-5);
  EXPECT_NEAR(corner.z(), 1.5 * (0.1 * 0.8 + spec), 1e-5);
}

TEST(Simulate, SixteenBitOutputHasSixteenBitDepth) {
  TempDir dir;
  RunScene(dir, Scene(kThreeLights, R"("output": {"format": "png", "bit_depth": 16},
                                  "heldout_lights": {"type": "list", "directions": [[0.2, 0.2, 0.96]]},
                                  "surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 6, "height_px": 6}]})"));
  cv::Mat image = ReadImage(dir / "out/images/img_001.png");
  EXPECT_EQ(image.depth(), CV_16U);
  EXPECT_EQ(ReadImage(dir / "out/truth/heldout/held_000.png").depth(), CV_16U);
  int finer_than_8_bit = 0;  // Values an 8-bit image scaled up (multiples of 257) cannot have.
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c)
      finer_than_8_bit += image.at<cv::Vec3w>(r, c)[0] % 257 != 0;
  EXPECT_GT(finer_than_8_bit, image.total() / 2);
}

TEST(Simulate, JpegOutputDecodesCloseToThePngRender) {
  TempDir dir;
  const std::string common =
      R"("surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 8, "height_px": 6}]},
                                "heldout_lights": {"type": "list", "directions": [[0.2, 0.2, 0.96]]})";
  RunScene(dir, Scene(kThreeLights, common), "png");
  RunScene(dir, Scene(kThreeLights, common + R"(, "output": {"format": "jpeg", "quality": 95})"),
           "jpeg");
  cv::Mat jpeg = ReadImage(dir / "jpeg/images/img_001.jpg"),
          png = ReadImage(dir / "png/images/img_001.png");
  ASSERT_EQ(jpeg.type(), CV_8UC3);
  ASSERT_EQ(jpeg.size(), png.size());
  // Quality 95 on a smooth image: well under two 8-bit levels on average.
  EXPECT_LT(cv::norm(jpeg, png, cv::NORM_L1) / jpeg.total() / 3, 2.0);
  // Truth carries no compression: the held-out render is the PNG one.
  EXPECT_EQ(cv::norm(ReadImage(dir / "jpeg/truth/heldout/held_000.png"),
                     ReadImage(dir / "png/truth/heldout/held_000.png"), cv::NORM_INF),
            0);
  EXPECT_EQ(ReadCapture(dir / "jpeg/capture.json").images[0].path.extension(), ".jpg");
}

TEST(Simulate, ExrOutputKeepsFloatValues) {
  TempDir dir;
  RunScene(dir, Scene(kThreeLights,
                      R"("albedo": {"color": [0.3, 0.5, 0.7]}, "output": {"format": "exr"})"));
  cv::Mat image = ReadImage(dir / "out/images/img_002.exr");
  EXPECT_EQ(image.type(), CV_32FC3);
  const double lz = ReadLp(dir / "out/truth/lights_camera.lp")[2].direction.z();
  EXPECT_NEAR(At(ReadRgb(dir / "out/images/img_002.exr"), 5, 5).z(), 0.7 * lz, kFloat);
}

void ExpectInputError(const std::string& text, const std::string& needle) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, text, "bad_scene.json");
  try {
    SimulateOptions options;
    options.quiet = true;
    Simulate(scene, dir / "out", options);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(scene.string()), std::string::npos) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
}

TEST(Simulate, UnknownSceneKeysThrowNamingTheKeyAndTheFile) {
  ExpectInputError(Scene(kThreeLights, R"("surface": {"heigth_scale": 2})"), "heigth_scale");
  ExpectInputError(Scene(kThreeLights, R"("shadow": {})"), "shadow");
  ExpectInputError(Scene(kThreeLights, R"("specular": {"strength": 0.2, "exp": 3})"), "exp");
  ExpectInputError(Scene(kThreeLights, R"("output": {"format": "png", "quality": 90})"), "quality");
}

TEST(Simulate, BadSceneValuesThrowInputErrorNamingTheFile) {
  ExpectInputError("{not json", "not valid JSON");
  ExpectInputError(R"({"format": "ptmkit-capture", "format_version": 1})", "format");
  ExpectInputError(
      R"({"format": "ptmkit-scene", "format_version": 2, "image": {"width": 8, "height": 8}})",
      "format_version");
  ExpectInputError(Scene(kThreeLights, "", 0, 48), "image.width");
  ExpectInputError(Scene(R"({"type": "spiral", "count": 5, "max_elevation_deg": 95})", ""),
                   "max_elevation_deg");
  ExpectInputError(Scene(R"({"type": "dome", "count": 5})", ""), "lights.type");
  ExpectInputError(Scene(R"({"type": "list", "directions": [[0, 0, -1]]})", ""),
                   "above the surface");
  ExpectInputError(
      Scene(
          kThreeLights,
          R"("surface": {"features": [{"type": "bump", "center_px": [3, 3], "sigma_px": -2, "height_px": 1}]})"),
      "surface.features[0].sigma_px");
  ExpectInputError(Scene(kThreeLights, R"("turntable": {"angles_deg": [0, 10]})"), "angles_deg");
  ExpectInputError(Scene(kThreeLights, R"("turntable": {"angles_deg": [5, 10, 20]})"),
                   "reference pose");
  ExpectInputError(Scene(kThreeLights, R"("output": {"format": "jpeg", "quality": 101})"),
                   "output.quality");
  ExpectInputError(Scene(kThreeLights, R"("output": {"format": "png", "bit_depth": 12})"),
                   "bit_depth");
  ExpectInputError(
      Scene(kThreeLights, R"("heldout_lights": {"type": "list", "directions": [[0.6, 0, 0.8]]})"),
      "coincides with capture light 1");
}

TEST(Simulate, EffectsThatAreNotNamedDoNotChangeTheOutput) {
  TempDir dir;
  const std::string base =
      R"("seed": 3, "surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 6, "height_px": 6}]})";
  RunScene(dir, Scene(kThreeLights, base), "plain");
  RunScene(dir, Scene(kThreeLights, base), "again");
  RunScene(dir,
           Scene(kThreeLights, base + R"(, "noise": false, "shadows": false, "specular": false)"),
           "off");
  RunScene(dir, Scene(kThreeLights, base + R"(, "noise": {"sigma": 0.02})"), "noisy");
  RunScene(dir, Scene(kThreeLights, base + R"(, "noise": {"sigma": 0.02})"), "noisy_again");
  for (int i = 0; i < 3; ++i) {
    const std::string name = "images/img_00" + std::to_string(i) + ".png";
    cv::Mat plain = ReadImage(dir / "plain" / name);
    EXPECT_EQ(cv::norm(plain, ReadImage(dir / "again" / name), cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(plain, ReadImage(dir / "off" / name), cv::NORM_INF), 0);
    // Noise, once named, changes the image and is the same for the same seed.
    EXPECT_GT(cv::norm(plain, ReadImage(dir / "noisy" / name), cv::NORM_INF), 2);
    EXPECT_EQ(cv::norm(ReadImage(dir / "noisy" / name), ReadImage(dir / "noisy_again" / name),
                       cv::NORM_INF),
              0);
  }
}

TEST(Simulate, HeldoutRendersAreNoiseFreeAtTheReferencePose) {
  TempDir dir;
  const SimulateSummary summary = RunScene(
      dir,
      Scene(
          R"({"type": "spiral", "count": 4})",
          R"("surface": {"features": [{"type": "bump", "center_px": [32, 24], "sigma_px": 6, "height_px": 6}]},
                        "noise": {"sigma": 0.05}, "turntable": {"max_deg": 20},
                        "heldout_lights": {"type": "rings", "rings": [{"elevation_deg": 40, "count": 3, "azimuth_offset_deg": 10}]})"));
  EXPECT_EQ(summary.heldout, 3);
  EXPECT_EQ(summary.effects, "lambert,turntable,noise,png8");
  cv::Mat normals = ReadRgb(dir / "out/truth/normals.exr");
  const fs::path lp = dir / "out/truth/heldout.lp";
  for (const LpEntry& light : ReadLp(lp)) {
    EXPECT_NEAR(std::asin(light.direction.z()) * 180 / std::numbers::pi, 40, 1e-9);
    cv::Mat rgb = ReadRgb(ResolveLpImage(light.name, lp.parent_path()));
    for (int r = 12; r < 36; r += 3)  // Inside the turning disc (radius 24 about 31.5, 23.5).
      for (int c = 20; c < 44; c += 3)
        ASSERT_NEAR(At(rgb, r, c).x(), 0.7 * std::max(0.0, At(normals, r, c).dot(light.direction)),
                    kHalf8 + kHalf16);
  }
}

TEST(Simulate, SphereHighlightSitsAtTheMirrorDirectionAndIsMasked) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          R"({"type": "list", "directions": [[0.5, 0.3, 0.8124038]]})",
          R"("albedo": {"color": [0.1, 0.1, 0.1]}, "spheres": [{"center_px": [40, 24], "radius_px": 15}],
                    "output": {"format": "exr"})"));
  cv::Mat rgb = ReadRgb(dir / "out/images/img_000.exr"), grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  // The highlight is where the normal is the half vector h: centre + radius (h_x, -h_y) in pixels.
  // Its centroid (pixels above a tenth of the peak) lands there to a fraction of a pixel, because
  // the sphere is supersampled (about 0.01 px measured; the lobe is slightly asymmetric).
  constexpr double kCentroidTolerancePx = 0.1;
  const Eigen::Vector3d h =
      (Eigen::Vector3d(0.5, 0.3, 0.8124038).normalized() + Eigen::Vector3d::UnitZ()).normalized();
  double peak, sum = 0, sx = 0, sy = 0;
  cv::minMaxLoc(grey, nullptr, &peak);
  for (int r = 0; r < grey.rows; ++r)
    for (int c = 0; c < grey.cols; ++c)
      if (double w = grey.at<float>(r, c) - 0.1 * peak; w > 0 && std::hypot(c - 40, r - 24) < 15)
        sum += w, sx += w * c, sy += w * r;
  EXPECT_GT(peak, 0.5);
  EXPECT_NEAR(sx / sum, 40 + 15 * h.x(), kCentroidTolerancePx);
  EXPECT_NEAR(sy / sum, 24 - 15 * h.y(), kCentroidTolerancePx);
  EXPECT_LT(At(rgb, 24, 40 - 12).x(), 0.05);  // Mostly dark away from the highlight.
  cv::Mat mask = ReadImage(dir / "out/truth/mask.png");
  EXPECT_EQ(mask.at<uint8_t>(24, 40), 0);
  EXPECT_EQ(mask.at<uint8_t>(24, 10), 255);
  const Capture capture = ReadCapture(dir / "out/capture.json");
  ASSERT_EQ(capture.spheres.size(), 1u);
  EXPECT_EQ(capture.spheres[0].radius_px, 15);
}

TEST(Simulate, ResponseCurvesBrightColoursTowardWhiteAndLeavesDarkOnesLinear) {
  TempDir dir;
  const std::string bright =
      R"("albedo": {"color": [0.9, 0.4, 0.1]}, "exposure": {"gain": 4}, "output": {"format": "exr"})";
  const char* overhead = R"({"type": "list", "directions": [[0, 0, 1]]})";
  RunScene(dir, Scene(overhead, bright), "clipped");
  RunScene(dir, Scene(overhead, bright + R"(, "response": {"knee": 0.5})"), "washed");
  RunScene(
      dir,
      Scene(overhead,
            R"("albedo": {"color": [0.3, 0.2, 0.1]}, "response": {}, "output": {"format": "exr"})"),
      "dark");
  const Eigen::Vector3d clipped = At(ReadRgb(dir / "clipped/images/img_000.exr"), 5, 5);
  const Eigen::Vector3d washed = At(ReadRgb(dir / "washed/images/img_000.exr"), 5, 5);
  EXPECT_EQ(clipped, Eigen::Vector3d(1, 1, 0.4f));  // Clipping alone keeps the blue channel's hue.
  EXPECT_GT(washed.minCoeff(), 0.9);                // The response takes it nearly to white...
  EXPECT_LT(washed.maxCoeff(), 1.0);                // ...through a shoulder that never clips.
  EXPECT_LT(At(ReadRgb(dir / "dark/images/img_000.exr"), 5, 5).maxCoeff() - 0.3,
            kFloat);  // Below the knee.
  EXPECT_NEAR(At(ReadRgb(dir / "dark/images/img_000.exr"), 5, 5).z(), 0.1, kFloat);
}

TEST(Simulate, VignettingDarkensTheCornersByItsStrength) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          R"({"type": "list", "directions": [[0, 0, 1]]})",
          R"("albedo": {"color": [0.5, 0.5, 0.5]}, "vignetting": {"strength": 0.4}, "output": {"format": "exr"})",
          65, 49));
  cv::Mat rgb = ReadRgb(dir / "out/images/img_000.exr");
  EXPECT_NEAR(At(rgb, 24, 32).x(), 0.5, kFloat);
  EXPECT_NEAR(At(rgb, 0, 0).x(), 0.5 * 0.6, kFloat);
  EXPECT_NEAR(At(rgb, 48, 64).x(), 0.5 * 0.6, kFloat);
}

TEST(Simulate, LightSetsFollowTheirSpecification) {
  TempDir dir;
  RunScene(
      dir,
      Scene(
          R"({"type": "spiral", "count": 25, "min_elevation_deg": 20, "max_elevation_deg": 60})",
          R"("heldout_lights": {"type": "arc", "count": 5, "azimuth_deg": 90, "min_elevation_deg": 30, "max_elevation_deg": 150})"),
      "spiral");
  std::vector<LpEntry> spiral = ReadLp(dir / "spiral/truth/lights_camera.lp");
  ASSERT_EQ(spiral.size(), 25u);
  for (const LpEntry& e : spiral) {
    double elevation = std::asin(e.direction.z()) * 180 / std::numbers::pi;
    EXPECT_GE(elevation, 20 - 1e-9);
    EXPECT_LE(elevation, 60 + 1e-9);
  }
  std::vector<LpEntry> arc = ReadLp(dir / "spiral/truth/heldout.lp");
  ASSERT_EQ(arc.size(), 5u);
  // Elevations 30, 60, 90, 120, 150 in the y-z plane (azimuth 90): the middle one is overhead and
  // past 90 degrees the lamp is over on the far side.
  EXPECT_NEAR(arc[0].direction.x(), 0, 1e-12);
  EXPECT_GT(arc[0].direction.y(), 0.8);
  EXPECT_NEAR(arc[2].direction.z(), 1, 1e-12);
  EXPECT_LT(arc[4].direction.y(), -0.8);

  RunScene(
      dir,
      Scene(R"({"type": "arc", "count": 3, "min_elevation_deg": 30, "max_elevation_deg": 90})", ""),
      "arc");
  const Capture capture = ReadCapture(dir / "arc/capture.json");
  EXPECT_EQ(capture.kind, CaptureKind::kManual);
  EXPECT_EQ(*capture.images[1].arc_elevation_deg, 60);
  EXPECT_EQ(*capture.images[1].light_in_object, *capture.images[1].light_in_camera);
}

// The O(pixels) horizon sweep against brute-force ray marching (0.05 px steps, bilinear heights)
// on a field of bumps, for lights from every side and at diagonals. The sweep interpolates its
// horizon across rows for lights off the axes, which blurs it slightly, and softens edges over
// about a pixel: some pixels along shadow edges disagree. Measured: none for axis-aligned lights,
// at most 1.1% of the image (a fraction of the edge pixels) at 15 degrees elevation.
TEST(Simulate, ShadowSweepAgreesWithRayMarching) {
  constexpr double kMaxDisagreeingFraction = 0.015;
  const int w = 96, h = 80;
  cv::Mat height(h, w, CV_32F), height_t;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      auto bump = [&](double x, double y, double s, double a) {
        return a * std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * s * s));
      };
      height.at<float>(r, c) =
          static_cast<float>(bump(30, 30, 6, 10) + bump(65, 50, 9, 14) + bump(50, 15, 3, 4));
    }
  cv::transpose(height, height_t);
  auto sample = [&](double x, double y) {
    int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    double fx = x - x0, fy = y - y0;
    auto at = [&](int yy, int xx) {
      return height.at<float>(std::clamp(yy, 0, h - 1), std::clamp(xx, 0, w - 1));
    };
    return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
           fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
  };
  for (double azimuth : {0.0, 35.0, 90.0, 150.0, 200.0, 250.0, 315.0}) {
    for (double elevation : {15.0, 35.0}) {
      const double a = azimuth * std::numbers::pi / 180, e = elevation * std::numbers::pi / 180;
      const Eigen::Vector3d light(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a),
                                  std::sin(e));
      cv::Mat lit, scratch;
      sim::ComputeLitMap(height, height_t, light, &lit, &scratch);
      int disagree = 0;
      const double step = 0.05, dc = std::cos(a) * step, dr = -std::sin(a) * step,
                   rise = std::tan(e) * step;
      for (int r = 0; r < h; ++r) {
        for (int c = 0; c < w; ++c) {
          bool shadowed = false;
          double x = c, y = r, z = height.at<float>(r, c);
          while (!shadowed && x >= 0 && x <= w - 1 && y >= 0 && y <= h - 1 && z < 20) {
            x += dc, y += dr, z += rise;
            shadowed = x >= 0 && x <= w - 1 && y >= 0 && y <= h - 1 && sample(x, y) > z + 1e-3;
          }
          disagree += (lit.at<float>(r, c) > 0.5) == shadowed;
        }
      }
      EXPECT_LT(disagree, kMaxDisagreeingFraction * w * h)
          << "azimuth " << azimuth << " elevation " << elevation;
    }
  }
}

}  // namespace
}  // namespace ptm
