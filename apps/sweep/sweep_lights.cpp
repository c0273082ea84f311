// Lights: the closed form (mirror reflection at the highlight's centroid) against the Ceres
// refinement, and the refinement's knobs (robust loss, highlight-model supersampling,
// iterations), plus sphere detection instead of the manifest's hint.
// Error: mean angle between each image's light and the simulator's truth, degrees.
#include <algorithm>
#include <cmath>
#include <map>

#include "apps/sweep/scenes.h"
#include "capture/base/error.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "lights/lights.h"

namespace ptm::bench {
namespace {
namespace fs = std::filesystem;

struct LightsSetting {
  std::string name;
  LightsOptions lights;
};

std::vector<LightsSetting> LightsSettings(const BenchOptions& o) {
  std::vector<LightsSetting> s;
  auto add = [&](const std::string& name, auto edit) {
    LightsSetting x;
    x.name = name;
    edit(x.lights);
    s.push_back(x);
  };
  add("closed form (no refinement)", [](LightsOptions& l) { l.refine = false; });
  add("Ceres, huber loss (default)", [](LightsOptions&) {});
  if (o.tiny) return s;
  add("Ceres, cauchy loss", [](LightsOptions& l) { l.loss = "cauchy"; });
  add("Ceres, no robust loss", [](LightsOptions& l) { l.loss = "none"; });
  add("Ceres, supersample 1", [](LightsOptions& l) { l.supersample = 1; });
  if (!o.quick) add("Ceres, supersample 2", [](LightsOptions& l) { l.supersample = 2; });
  add("Ceres, supersample 5", [](LightsOptions& l) { l.supersample = 5; });
  add("Ceres, 5 iterations", [](LightsOptions& l) { l.max_iterations = 5; });
  if (!o.quick) {
    add("Ceres, 15 iterations", [](LightsOptions& l) { l.max_iterations = 15; });
    add("closed form, spheres detected (no hint)", [](LightsOptions& l) { l.refine = false, l.detect = true; });
    add("Ceres, spheres detected (no hint)", [](LightsOptions& l) { l.detect = true; });
  }
  return s;
}

void SweepScene(const BenchOptions& o, const SimScene& scene, StageResult* result) {
  const Capture capture = ReadCapture(scene.capture);
  std::map<std::string, Eigen::Vector3d> truth;
  for (const LpEntry& e : ReadLp(scene.dir / "truth" / "lights_camera.lp")) truth[LpBasename(e.name)] = e.direction;
  for (LightsSetting s : LightsSettings(o)) {
    s.lights.threads = o.threads;
    s.lights.quiet = true;
    s.lights.overlays = false;
    s.lights.Check();
    LightsResult r;
    BenchRow row;
    row.seconds = MedianSeconds(o.Repeats(), [&] { r = FindLights(capture, s.lights); });
    double sum = 0, worst = 0;
    int n = 0, missing = 0;
    for (const ImageLight& im : r.images) {
      const auto it = truth.find(im.path.filename().string());
      if (it == truth.end()) throw InputError(scene.dir.string(), "no true light for " + im.path.string());
      if (!im.has_direction || im.status != LightStatus::kOk) {  // Flagged: not a light to use.
        ++missing;
        continue;
      }
      const double a = AngleDeg(im.light_in_camera.normalized(), it->second.normalized());
      sum += a, worst = std::max(worst, a), ++n;
    }
    row.stage = "lights";
    row.scene = scene.name;
    row.setting = s.name;
    row.error = n ? sum / n : NAN;
    row.error_unit = "deg";
    row.time_unit = "find spheres + lights, " + std::to_string(scene.images) + " images " +
                    std::to_string(scene.width) + "x" + std::to_string(scene.height);
    row.repeats = o.Repeats();
    row.eligible = missing == 0 && n > 0;
    row.detail = "worst " + Fixed(worst, 3) + " deg" +
                 (missing ? ", " + std::to_string(missing) + " image(s) without an ok light" : "");
    AddRow(o, result, std::move(row));
  }
}

}  // namespace

StageResult SweepLights(const BenchOptions& o) {
  StageResult result;
  SweepScene(o, PrepareScene(o, "sphere", o.tiny ? "sphere_tiny" : "sphere", o.tiny ? TinyPatch(12, 0) : nlohmann::json::object()), &result);
  if (!o.quick && !o.tiny) {
    // A broader, dimmer highlight in noisy photographs: where the refinement should earn its time.
    const nlohmann::json noisy = {
        {"spheres", {{{"center_px", {362, 36}}, {"radius_px", 30}, {"exponent", 100}, {"strength", 0.6}}}},
        {"noise", {{"sigma", 0.01}}}};
    SweepScene(o, PrepareScene(o, "sphere", "sphere_broad_noise", noisy), &result);
  }
  // A chrome ball as photographed (faint rim, floor and window reflected, stand, flare).
  if (!o.tiny) SweepScene(o, PrepareScene(o, "chrome_ball", "chrome_ball", nlohmann::json::object()), &result);
  result.description =
      "Scenes: samples/sphere.json (the relief with a glossy black sphere of radius 30 px, 40 lights "
      "15-75 degrees, 400x300)" +
      std::string(o.quick || o.tiny ? "" : "; sphere_broad_noise, the same with a broader, dimmer highlight "
                                          "(exponent 100, strength 0.6) and read noise sigma 0.01") +
      std::string(o.tiny ? "" : "; samples/chrome_ball.json (a chrome ball of radius 100 px as photographed: "
                                "faint rim on a black backdrop, window and floor reflected, table edge, "
                                "stand, flare, highlight shoulder, 24 lights)") +
      ". Error: mean angle between each image's ok light (camera frame) and truth/lights_camera.lp, "
      "degrees; the worst beside it, and the images without an ok light. Seconds: FindLights in memory (decoding, sphere outline, "
      "highlights, refinement and covariance; no files written).";
  return result;
}

}  // namespace ptm::bench
