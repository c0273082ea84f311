// Shared by the lights tests: a temporary folder, small simulator scenes with a sphere, and
// angle measurements against the simulator's truth.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>

#include "capture/lp.h"
#include "capture/sim/simulate.h"
#include "lights/lights.h"
#include "tests/support/test_support.h"

namespace ptm::test {

// The shared temporary folder (tests/support/test_support.h), under the name these tests use.
using LightsTempDir = TempDir;

inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.normalized().cross(b.normalized()).norm(),
                    a.normalized().dot(b.normalized())) *
         180 / std::numbers::pi;
}

// A simulator scene: a flat grey plane with glossy spheres, `lights` a JSON light set.
// `spheres` is the JSON array body, e.g. {"center_px": [60, 45], "radius_px": 30}.
inline std::string SphereScene(const std::string& lights, const std::string& spheres,
                               int width = 120, int height = 90, const std::string& extra = "") {
  std::ostringstream s;
  s << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": )" << width
    << R"(, "height": )" << height
    << R"(}, "seed": 5, "albedo": {"color": [0.6, 0.55, 0.5], "noise": {"amplitude": 0.1, "scale_px": 6}},
      "lights": )"
    << lights << R"(, "spheres": [)" << spheres << "]" << extra << "}";
  return s.str();
}

// Writes the scene and simulates it into dir/sim; returns dir/sim/capture.json.
inline std::filesystem::path SimulateScene(const std::filesystem::path& dir,
                                           const std::string& scene) {
  std::ofstream(dir / "scene.json") << scene;
  SimulateOptions options;
  options.quiet = true;
  return Simulate(dir / "scene.json", dir / "sim", options).capture_path;
}

// The truth light of every image, by file name.
inline std::map<std::string, Eigen::Vector3d> TruthLights(const std::filesystem::path& sim_dir) {
  std::map<std::string, Eigen::Vector3d> truth;
  for (const LpEntry& e : ReadLp(sim_dir / "truth" / "lights_camera.lp"))
    truth[LpBasename(e.name)] = e.direction;
  return truth;
}

struct ErrorStats {
  double mean = 0, max = 0;
  int n = 0;
};

// Mean and worst angle between each image's light (images with `status` only) and the truth.
inline ErrorStats LightErrors(const LightsResult& r,
                              const std::map<std::string, Eigen::Vector3d>& truth,
                              LightStatus status = LightStatus::kOk, bool closed_form = false) {
  ErrorStats s;
  for (const ImageLight& im : r.images) {
    if (im.status != status || !im.has_direction) continue;
    const Eigen::Vector3d& t = truth.at(im.path.filename().string());
    const Eigen::Vector3d d = closed_form ? im.spheres[0].direction_closed : im.light_in_camera;
    const double e = AngleDeg(d, t);
    s.mean += e, s.max = std::max(s.max, e), ++s.n;
  }
  if (s.n) s.mean /= s.n;
  return s;
}

}  // namespace ptm::test
