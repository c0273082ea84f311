// Shared pieces of the stage sweeps: simulated scenes (cached in DIR/scenes/), the held-out
// truth, median timing, progress lines.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/sweep/sweep.h"

namespace ptm::bench {

struct SimScene {
  std::string name;               // Folder name under DIR/scenes/.
  std::filesystem::path dir;      // DIR/scenes/NAME
  std::filesystem::path capture;  // DIR/scenes/NAME/capture.json
  int width = 0, height = 0, images = 0;
};

// Simulates samples/SAMPLE.json, its top-level keys replaced by `patch` (JSON merge patch),
// into DIR/scenes/NAME. A folder already holding that exact scene is reused (a rerun behaves
// like make). Throws InputError naming the sample when it is missing or invalid.
SimScene PrepareScene(const BenchOptions& options, const std::string& sample, const std::string& name,
                      const nlohmann::json& patch = nlohmann::json::object());

// The patch --tiny applies to a sample: `lights` capture lights and `heldout` held-out ones (0:
// none), the sample's elevations kept.
nlohmann::json TinyPatch(int lights, int heldout);

// The simulator's renders at held-out lights (object frame) of a scene.
struct Heldout {
  std::vector<std::filesystem::path> images;
  std::vector<Eigen::Vector3d> lights;
};
Heldout ReadHeldout(const SimScene& scene);

// The median of `values` (0 when empty).
double Median(std::vector<double> values);

// Median wall-clock seconds of `repeats` calls of `fn` (at least one).
double MedianSeconds(int repeats, const std::function<void()>& fn);

// "bench: LINE" on stderr unless quiet.
void Say(const BenchOptions& options, const std::string& line);

// Classic-locale fixed-point text ("%.*f").
std::string Fixed(double value, int digits);

// The angle between two directions, degrees.
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Prints the row's result and appends it.
void AddRow(const BenchOptions& options, StageResult* result, BenchRow row);

}  // namespace ptm::bench
