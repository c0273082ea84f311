// `ptm lights` on spheres as real photographs show them (the simulator's samples/chrome_ball,
// small_spheres and border_spheres: a chrome ball with a faint rim on a black backdrop, a table
// edge, a window and a floor reflected, a stand over the rim, flare; two small glossy balls by
// the corners; balls cut by the border), each with the true circles as hints, with rough hints
// given as rough as they are, and with no hint. What must hold in every case: no light that is
// more than 5 degrees off carries status ok; where a sphere is found, its circle is within 2% of
// its radius.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/manifest.h"
#include "lights/lights.h"
#include "model/model_io.h"
#include "render/cpu_render.h"
#include "tests/lights/lights_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

constexpr double kMaxOkErrorDeg = 5;  // The issue's promise: no ok light further off.
constexpr double kCirclePct = 2;      // Centre and radius within 2% of the radius.

struct Truth {
  std::vector<Eigen::Vector3d> spheres;  // {cx, cy, r} of the scene.
  std::map<std::string, Eigen::Vector3d> lights;
};

// `patch` is merged into the sample's scene (JSON merge patch) before it is simulated.
Truth Simulate(const fs::path& dir, const std::string& sample,
               const nlohmann::json& patch = nlohmann::json::object()) {
  std::ifstream in(fs::path(PTM_SOURCE_DIR) / "samples" / (sample + ".json"));
  nlohmann::json scene = nlohmann::json::parse(in);
  scene.merge_patch(patch);
  fs::create_directories(dir);
  std::ofstream(dir / "scene.json") << scene.dump(1);
  Truth t;
  for (const nlohmann::json& s : scene["spheres"])
    t.spheres.emplace_back(s["center_px"][0].get<double>(), s["center_px"][1].get<double>(),
                           s["radius_px"].get<double>());
  SimulateOptions o;
  o.quiet = true;
  Simulate(dir / "scene.json", dir / "sim", o);
  t.lights = test::TruthLights(dir / "sim");
  return t;
}

enum class Hint { kExact, kRough, kNone };

LightsResult FindWith(const fs::path& dir, const Truth& t, Hint hint, LightsOptions o = {}) {
  o.quiet = true;
  for (const Eigen::Vector3d& s : t.spheres) {
    if (hint == Hint::kExact) o.spheres.push_back(s);
    // 5 px off diagonally, the radius 5% large, and said to be that rough.
    if (hint == Hint::kRough) o.spheres.emplace_back(s.x() + 3.5355, s.y() - 3.5355, 1.05 * s.z());
  }
  if (hint == Hint::kRough) o.hint_tolerance_px = 5, o.hint_tolerance_fraction = 0.05;
  if (hint == Hint::kNone) o.detect = true;
  return FindLights(ReadCapture(dir / "sim" / "capture.json"), o);
}

// Every ok light within kMaxOkErrorDeg of the truth; returns their mean error.
double CheckOkLights(const LightsResult& r, const Truth& t, const std::string& what) {
  double sum = 0;
  int n = 0;
  for (const ImageLight& im : r.images) {
    if (im.status != LightStatus::kOk) continue;
    const double e = test::AngleDeg(im.light_in_camera, t.lights.at(im.path.filename().string()));
    EXPECT_LT(e, kMaxOkErrorDeg) << what << ": " << im.path.filename() << " is ok";
    sum += e, ++n;
  }
  return n ? sum / n : 0;
}

// Each found sphere (not suspect) on a true one lies within kCirclePct of it; returns how many
// were found.
int CheckCircles(const LightsResult& r, const Truth& t, const std::string& what) {
  int found = 0;
  for (const Eigen::Vector3d& truth : t.spheres) {
    for (const SphereFit& f : r.spheres) {
      if (f.suspect || (f.geom.head<2>() - truth.head<2>()).norm() > truth.z()) continue;
      ++found;
      EXPECT_LT((f.geom.head<2>() - truth.head<2>()).norm(), kCirclePct / 100 * truth.z()) << what;
      EXPECT_LT(std::abs(f.geom.z() - truth.z()), kCirclePct / 100 * truth.z()) << what;
    }
  }
  return found;
}

// The mean over the ok lights of each one's error over its stated deviation, which every ok
// light must state (finite, positive); `ok` gets how many were ok.
double MeanErrOverSigma(const LightsResult& r, const Truth& t, int* ok) {
  double ratio = 0;
  *ok = 0;
  for (const ImageLight& im : r.images) {
    if (im.status != LightStatus::kOk) continue;
    EXPECT_TRUE(std::isfinite(im.uncertainty_deg) && im.uncertainty_deg > 0) << im.path;
    ratio += test::AngleDeg(im.light_in_camera, t.lights.at(im.path.filename().string())) /
             im.uncertainty_deg;
    ++*ok;
  }
  return *ok ? ratio / *ok : 0;
}

// The chrome ball, its rim 1-6 levels above the backdrop: found from each start, and its lights
// within the issue's 0.5 degrees on average (bench/lights_real.sh measures 0.13-0.16 from each
// start: docs/lights.md).
TEST(LightsRealSpheres, ChromeBallWithFaintRimStandAndFlare) {
  test::LightsTempDir dir;
  const Truth t = Simulate(dir.path(), "chrome_ball");
  for (Hint h : {Hint::kExact, Hint::kRough, Hint::kNone}) {
    const std::string what = "hint " + std::to_string(static_cast<int>(h));
    const LightsResult r = FindWith(dir.path(), t, h);
    EXPECT_EQ(CheckCircles(r, t, what), 1) << what;
    EXPECT_GE(r.summary.ok, 20) << what;
    EXPECT_LT(CheckOkLights(r, t, what), 0.5) << what;
  }
}

// The same chrome ball drawn with another seed and 0.1 / 0.8 px off its place: detection's best
// circle is then a reflection's inside the ball (r 18, a rim on 69% of it against the ball's
// 62%), whose rim the images do not show. The ball, the next good circle that overlapped it, is
// tried in its place (bench/lights_seeds.sh found the case; it exited 2 before): found, with
// the warning that says so.
TEST(LightsRealSpheres, ChromeBallFoundWhenAReflectionOutscoresIt) {
  test::LightsTempDir dir;
  const Truth t = Simulate(dir.path(), "chrome_ball",
                           {{"seed", 5},
                            {"spheres", {{{"center_px", {199.9098300565, 140.774388331}},
                                          {"radius_px", 100},
                                          {"material", "chrome"},
                                          {"backdrop",
                                           {{"radius_px", 260},
                                            {"color", {0.004, 0.004, 0.004}},
                                            {"table_y_px", 205},
                                            {"table_color", {0.02, 0.018, 0.015}}}},
                                          {"stand", {{"width_px", 26}, {"color", {0.012, 0.012, 0.012}}}}}}}});
  const LightsResult r = FindWith(dir.path(), t, Hint::kNone);
  ASSERT_EQ(r.spheres.size(), 1u);
  EXPECT_EQ(CheckCircles(r, t, "reflection first"), 1);
  EXPECT_GE(r.summary.ok, 20);
  EXPECT_LT(CheckOkLights(r, t, "reflection first"), 0.5);
  bool said = false;
  for (const std::string& w : r.summary.warnings) said |= w.find("tried instead") != std::string::npos;
  EXPECT_TRUE(said) << "no warning names the circle tried instead";
}

// Two balls of radius 20 px by the top corners, one without a hint in the manifest: found by
// detection too, and their lights within 0.1 degrees on average (measured 0.005 from the true
// circles and from none, 0.06 from the rough hints).
TEST(LightsRealSpheres, SmallSpheresByTheCorners) {
  test::LightsTempDir dir;
  const Truth t = Simulate(dir.path(), "small_spheres");
  for (Hint h : {Hint::kExact, Hint::kRough, Hint::kNone}) {
    const std::string what = "hint " + std::to_string(static_cast<int>(h));
    const LightsResult r = FindWith(dir.path(), t, h);
    EXPECT_EQ(CheckCircles(r, t, what), 2) << what;
    EXPECT_EQ(r.summary.ok, 24) << what;
    EXPECT_LT(CheckOkLights(r, t, what), 0.1) << what;
  }
}

// The chrome ball as a camera's JPEG (quality 95): the rim's block and ringing errors are the
// same in every image, so its circle is 0.6 px off (bench/lights_real.sh; 0.06 as PNG) and the
// lights 0.73 degrees. No light may be ok and wrong, and the uncertainty must say so: the fit's
// covariance, which takes the rim points' errors as independent, said 0.04 degrees; the halves
// of the rim disagreed, and that went into it. Now the circle is right (0.01 px) and the error is
// the clipped lamp's under JPEG (errors over deviations 2.30; 1.15 since the clip level comes
// from the images, docs/lights.md).
TEST(LightsRealSpheres, AChromeBallAsJpegSaysHowUncertainItIs) {
  test::LightsTempDir dir;
  const Truth t =
      Simulate(dir.path(), "chrome_ball",
               {{"output", {{"format", "jpeg"}, {"quality", 95}, {"bit_depth", nullptr}}}});
  const LightsResult r = FindWith(dir.path(), t, Hint::kExact);
  EXPECT_EQ(CheckCircles(r, t, "jpeg"), 1);
  CheckOkLights(r, t, "jpeg");
  int ok = 0;
  const double ratio = MeanErrOverSigma(r, t, &ok);
  ASSERT_GE(ok, 20);
  EXPECT_LT(ratio, 3);  // Before the halves: 17.
}

// A harder one, as a dark room and a cheap lens give: a chrome ball of radius 90 in a 512x340
// frame, room and backdrop darker (the rim 2-3 levels up), 12 lights, a 1.3 px blur, JPEG 75.
// Detection's best circle there is an edge inside the ball (radius 37, its rim on 10% of the
// rays): before the rim-share check, two of its lights were ok and 21 and 38 degrees off
// (bench/lights_real.sh, chrome_dark). Whatever is found, no light may be ok and wrong; with the
// true circle the lights are within 5 degrees (measured 1.6 on average).
TEST(LightsRealSpheres, ADarkBlurredJpegChromeBallGivesNoWrongOkLight) {
  test::LightsTempDir dir;
  const nlohmann::json patch = nlohmann::json::parse(R"({
    "image": {"width": 512, "height": 340}, "seed": 12,
    "lights": {"type": "spiral", "count": 12, "min_elevation_deg": 20, "max_elevation_deg": 70},
    "spheres": [{"center_px": [300, 150], "radius_px": 90, "material": "chrome",
                 "backdrop": {"radius_px": 260, "color": [0.003, 0.003, 0.003], "table_y_px": 205,
                              "table_color": [0.02, 0.018, 0.015]},
                 "stand": {"width_px": 26, "color": [0.012, 0.012, 0.012]}}],
    "environment": {"room_color": [0.012, 0.012, 0.013]},
    "output": {"format": "jpeg", "quality": 75, "bit_depth": null}, "blur": {"sigma_px": 1.3}})");
  const Truth t = Simulate(dir.path(), "chrome_ball", patch);
  for (Hint h : {Hint::kExact, Hint::kNone}) {
    const std::string what = "hint " + std::to_string(static_cast<int>(h));
    LightsResult r;
    try {
      r = FindWith(dir.path(), t, h);
    } catch (const InputError&) {
      continue;  // Nothing found (exit 2) is an honest answer.
    }
    CheckOkLights(r, t, what);
    if (h == Hint::kExact) {
      EXPECT_GE(r.summary.ok, 10) << what;
    }
  }
}

// Balls cut by the border (a radius-150 glossy ball in a corner, a radius-15 chrome ball with its
// centre on the right edge): found from every start (detection judges the part of the outline
// inside the image; a rough hint's centre 3.5 px outside it is read over rays narrowed to stay
// inside), and no ok light is wrong: also without the refinement and with another loss, where
// the highlights cut by the border and the one-pixel ones on the small ball must be caught.
TEST(LightsRealSpheres, SpheresCutByTheBorderGiveNoWrongOkLight) {
  test::LightsTempDir dir;
  const Truth t = Simulate(dir.path(), "border_spheres");
  for (Hint h : {Hint::kExact, Hint::kRough, Hint::kNone}) {
    const std::string what = "hint " + std::to_string(static_cast<int>(h));
    const LightsResult r = FindWith(dir.path(), t, h);
    EXPECT_EQ(CheckCircles(r, t, what), 2) << what;
    CheckOkLights(r, t, what);
  }
  LightsOptions closed;
  closed.refine = false;
  LightsOptions cauchy;
  cauchy.loss = "cauchy";
  for (const LightsOptions& o : {closed, cauchy})
    CheckOkLights(FindWith(dir.path(), t, Hint::kExact, o), t, o.refine ? "cauchy" : "no refine");
  // img_011's highlight on the big ball lies 8 px below the image: the closed form takes the
  // visible part's centroid (7.9 degrees off) and must not be ok; the refinement fits the
  // visible part of the lobe and finds it (0.02 degrees).
  const auto img11 = [](const LightsResult& r) -> const ImageLight& {
    for (const ImageLight& im : r.images)
      if (im.path.filename() == "img_011.png") return im;
    throw std::runtime_error("img_011.png missing");
  };
  const LightsResult refined = FindWith(dir.path(), t, Hint::kExact);
  // Every ok light says how far off it may be (the chrome ball's clipped lamp said nothing
  // before: NaN), and says it honestly: the errors over their standard deviations average
  // within the issue's 0.67-1.5 (measured 1.36; 1.40 before the rim's curvature term: 1.9 on
  // the big ball, whose partial rim's error the arcs' jackknife sees only in part, 0.9 on the
  // small one; 1.87 before the jackknife was the rim model's own).
  int ok = 0;
  const double ratio = MeanErrOverSigma(refined, t, &ok);
  ASSERT_GE(ok, 8);
  EXPECT_GT(ratio, 0.67);
  EXPECT_LT(ratio, 1.5);
  EXPECT_EQ(img11(refined).status, LightStatus::kOk);
  EXPECT_LT(test::AngleDeg(img11(refined).light_in_camera, t.lights.at("img_011.png")), 0.5);
  const ImageLight& unrefined = img11(FindWith(dir.path(), t, Hint::kExact, closed));
  EXPECT_EQ(unrefined.status, LightStatus::kSuspect);
  EXPECT_NE(unrefined.reason.find("cut by the image border"), std::string::npos)
      << unrefined.reason;
}

// Two balls through a lens' blur (1 px) see each lamp with the same model error (the lobe's
// shape under the blur: each ball's lights are 0.2 deg off, and the two agree to a few
// hundredths), which averaging the two does not reduce: the combined deviation must say so.
// The issue's target, mean error over deviation within 0.67-1.5 (measured 1.16; 1.44 before the
// rim step's curvature term and five Gauss-Hermite points for the lobe's blur, 2.07 when the
// spheres' errors were taken as independent, 1.53 before the rim model's own jackknife).
TEST(LightsRealSpheres, TwoSpheresSharingAnErrorStateItHonestly) {
  test::LightsTempDir dir;
  const Truth t = Simulate(dir.path(), "small_spheres", {{"blur", {{"sigma_px", 1}}}});
  const LightsResult r = FindWith(dir.path(), t, Hint::kExact);
  CheckOkLights(r, t, "blur");
  int ok = 0;
  const double ratio = MeanErrOverSigma(r, t, &ok);
  ASSERT_GE(ok, 20);
  EXPECT_GT(ratio, 0.67);
  EXPECT_LT(ratio, 1.5);
}

// Real texture around the spheres: the cuneiform tablet of ../shared/data/real/tablet1.ptm,
// relit at each light, with a glossy and a chrome ball simulated into it. The simulator renders
// the scene twice, over a black and over a grey plane (float EXR, no noise); their difference
// is the plane's share of each pixel, so the balls' anti-aliased rims go over the tablet as a
// camera would see them. No hints: detection must find both balls among real relief and
// writing, and nothing else.
TEST(LightsRealSpheres, DetectedAmongTheRealTextureOfATablet) {
  const fs::path tablet = fs::path(PTM_SHARED_DIR) / "data" / "real" / "tablet1.ptm";
  if (!fs::exists(tablet)) GTEST_SKIP() << tablet << " is absent";
  test::LightsTempDir dir;
  constexpr double kGrey = 0.5;  // The second plane's albedo.
  for (const double albedo : {0.0, kGrey}) {
    std::ofstream(dir / "scene.json") << R"({"format": "ptmkit-scene", "format_version": 1,
      "image": {"width": 512, "height": 512}, "seed": 3, "albedo": {"color": [)"
                                      << albedo << ", " << albedo << ", " << albedo << R"(]},
      "lights": {"type": "spiral", "count": 24, "min_elevation_deg": 15, "max_elevation_deg": 75},
      "spheres": [{"center_px": [452, 60], "radius_px": 36},
                  {"center_px": [70, 440], "radius_px": 50, "material": "chrome"}],
      "environment": {"windows": [{"direction": [-0.4, 0.5, 0.7681146]}]},
      "output": {"format": "exr"}})";
    SimulateOptions so;
    so.quiet = true;
    Simulate(dir / "scene.json", dir / (albedo == 0 ? "black" : "grey"), so);
  }
  const Model model = ReadModel(tablet);
  const Capture black = ReadCapture(dir / "black" / "capture.json");
  const Capture grey = ReadCapture(dir / "grey" / "capture.json");
  Capture photos;
  fs::create_directories(dir / "photos");
  for (size_t i = 0; i < black.images.size(); ++i) {
    const Eigen::Vector3d light = *black.images[i].light_in_camera;
    RenderOptions ro;
    ro.light_in_object = light;
    cv::Mat relit;
    RenderToImage(RenderModel(model, ro), model).convertTo(relit, CV_32FC3, 1 / 255.0);
    const cv::Mat b = ReadImage(black.images[i].path), g = ReadImage(grey.images[i].path);
    ASSERT_EQ(relit.size(), b.size());
    // The plane's share: its grey render is kGrey * l_z (a flat Lambertian plane facing us).
    cv::Mat share = (g - b) / (kGrey * light.z());
    cv::cvtColor(relit, relit, cv::COLOR_BGR2RGB);  // ReadImage gives RGB.
    const cv::Mat photo = b + share.mul(relit);
    cv::Mat bgr;
    cv::cvtColor(photo, bgr, cv::COLOR_RGB2BGR);
    bgr.convertTo(bgr, CV_8UC3, 255);
    CaptureImage p;
    p.path = dir / "photos" / black.images[i].path.filename().replace_extension(".png");
    cv::imwrite(p.path.string(), bgr);
    photos.images.push_back(p);
  }
  // The balls' values are the simulator's linear light, written as they are.
  photos.encoding = Encoding::Linear("stated: the simulator's linear values");
  WriteCapture(dir / "photos" / "capture.json", photos);
  LightsOptions o;
  o.quiet = true;
  const LightsResult r = FindLights(ReadCapture(dir / "photos" / "capture.json"), o);
  Truth t;
  t.spheres = {{452, 60, 36}, {70, 440, 50}};
  for (const auto& [name, d] : test::TruthLights(dir / "black"))
    t.lights[fs::path(name).replace_extension(".png").string()] = d;
  EXPECT_EQ(r.spheres.size(), 2u);
  EXPECT_EQ(CheckCircles(r, t, "tablet"), 2);
  EXPECT_GE(r.summary.ok, 20);
  EXPECT_LT(CheckOkLights(r, t, "tablet"), 0.5);
}

}  // namespace
}  // namespace ptm
