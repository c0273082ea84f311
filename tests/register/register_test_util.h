// Shared by the register tests: a temporary folder, small simulated turntable scenes, static
// backgrounds painted in, and errors against the simulator's truth.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "capture/manifest.h"
#include "capture/sim/simulate.h"
#include "register/register.h"
#include "register/transform.h"
#include "tests/support/test_support.h"

namespace ptm::test {

// The shared temporary folder (tests/support/test_support.h), under the name these tests use.
using RegisterTempDir = TempDir;

// A small turntable scene in the style of samples/turntable.json: relief with bumps and
// grooves, painted regions, cast shadows, noise, a dark static surround. `turntable` is the
// JSON body of the turntable object after the centre (e.g. "\"max_deg\": 15").
inline std::string TurntableScene(int width, int height, int count, const std::string& turntable,
                                  double surround_radius) {
  const double cx = (width - 1) / 2.0, cy = (height - 1) / 2.0, s = std::min(width, height) / 150.0;
  std::ostringstream o;
  o << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": )" << width
    << R"(, "height": )" << height << R"(}, "seed": 3,
  "surface": {"features": [
    {"type": "bump", "center_px": [)" << cx - 35 * s << ", " << cy - 25 * s
    << R"(], "sigma_px": )" << 12 * s << R"(, "height_px": )" << 10 * s << R"(},
    {"type": "bump", "center_px": [)" << cx + 30 * s << ", " << cy + 20 * s
    << R"(], "sigma_px": )" << 15 * s << R"(, "height_px": )" << 12 * s << R"(},
    {"type": "groove", "points_px": [[)" << cx - 50 * s << ", " << cy + 30 * s << "], ["
    << cx + 10 * s << ", " << cy - 40 * s << R"(]], "sigma_px": 1.5, "depth_px": 2}],
    "texture": {"amplitude_px": 0.2, "scale_px": 5}},
  "albedo": {"color": [0.75, 0.62, 0.45], "noise": {"amplitude": 0.06, "scale_px": 12},
    "regions": [
      {"shape": "disc", "center_px": [)" << cx - 35 * s << ", " << cy - 25 * s
    << R"(], "radius_px": )" << 18 * s << R"(, "color": [0.8, 0.25, 0.2]},
      {"shape": "rect", "min_px": [)" << cx + 5 * s << ", " << cy - 45 * s << "], \"max_px\": ["
    << cx + 45 * s << ", " << cy - 28 * s << R"(], "color": [0.2, 0.45, 0.75]},
      {"shape": "disc", "center_px": [)" << cx + 30 * s << ", " << cy + 20 * s
    << R"(], "radius_px": )" << 12 * s << R"(, "color": [0.3, 0.65, 0.3]}]},
  "lights": {"type": "spiral", "count": )" << count
    << R"(, "min_elevation_deg": 15, "max_elevation_deg": 75},
  "heldout_lights": {"type": "spiral", "count": 8, "min_elevation_deg": 20, "max_elevation_deg": 70, "azimuth_offset_deg": 20},
  "shadows": {"strength": 1},
  "noise": {"sigma": 0.004, "shot": 0.002},
  "turntable": {"center_px": [)" << cx << ", " << cy << "], " << turntable
    << R"(, "surround_radius_px": )" << surround_radius << "}}";
  return o.str();
}

// Writes the scene and simulates it into dir/sim; returns dir/sim/capture.json.
inline std::filesystem::path SimulateScene(const std::filesystem::path& dir,
                                           const std::string& scene) {
  std::ofstream(dir / "scene.json") << scene;
  SimulateOptions options;
  options.quiet = true;
  return Simulate(dir / "scene.json", dir / "sim", options).capture_path;
}

struct Truth {
  Eigen::Vector2d center_px{0, 0};
  std::vector<double> angles_deg;
};

inline Truth ReadTruth(const std::filesystem::path& sim_dir) {
  std::ifstream in(sim_dir / "truth" / "turntable.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  return {{j["center_px"][0].get<double>(), j["center_px"][1].get<double>()},
          j["angles_deg"].get<std::vector<double>>()};
}

struct CornerStats {
  double mean_px = 0, max_px = 0;
  int n = 0;
};

// Corner displacement of every registered (not failed) image against the truth.
inline CornerStats CornerErrors(const RegisterResult& r, const Truth& t) {
  CornerStats s;
  const double ref = t.angles_deg[static_cast<size_t>(r.summary.reference)];
  for (size_t i = 0; i < r.images.size(); ++i) {
    if (r.images[i].status == RegisterStatus::kFailed) continue;
    const cv::Matx33d truth = reg::TurntableReferenceFromImage(t.angles_deg[i] - ref, t.center_px);
    const reg::CornerError e = reg::CornerDisplacement(r.images[i].reference_from_image, truth, r.size);
    s.mean_px += e.mean_px, s.max_px = std::max(s.max_px, e.max_px), ++s.n;
  }
  if (s.n) s.mean_px /= s.n;
  return s;
}

// The nominal angles a turntable would report: the truth off by up to `error_deg` (fixed
// pattern), so registration has to find the rest.
// "name: status (reason)" for every image that is not ok, for failure messages.
inline std::string NotOk(const RegisterResult& r) {
  std::string text;
  for (const ImageRegistration& im : r.images)
    if (im.status != RegisterStatus::kOk)
      text += "\n  " + im.path.filename().string() + ": " + ToString(im.status) + " (" + im.reason + ")";
  return text;
}

inline void PerturbNominal(Capture* capture, double error_deg) {
  for (size_t i = 1; i < capture->images.size(); ++i)
    if (capture->images[i].turntable_deg)
      *capture->images[i].turntable_deg += error_deg * (static_cast<int>((i * 7919) % 11) - 5) / 5.0;
}

}  // namespace ptm::test
