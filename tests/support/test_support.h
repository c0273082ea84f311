// Shared test fixtures: temporary folders, random models, synthetic image sets written as
// float EXR (exact) or 8-bit PNG, light sets.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "model/model.h"

namespace ptm::test {

// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command with stderr folded into stdout; the exit code and everything printed.
struct CommandResult {
  int code = -1;
  std::string output;
};
CommandResult RunCommand(const std::string& command);

// `count` lights spread over the hemisphere between the elevations (degrees), deterministic.
std::vector<Eigen::Vector3d> HemisphereLights(int count, double min_elevation_deg = 15,
                                              double max_elevation_deg = 85);
// `count` lights on one elevation ring.
std::vector<Eigen::Vector3d> RingLights(int count, double elevation_deg);

// A model of the given kind with coefficients drawn uniformly from [lo, hi].
Model RandomModel(int width, int height, Basis basis, Factoring factoring, unsigned seed, float lo = -0.3f,
                  float hi = 0.3f);

// Writes one image per light: colour(pixel, light) -> RGB (normalised). EXR (float) when
// `extension` is ".exr", else 8-bit (".png") rounded. Returns the paths.
using ColourFn = std::function<void(int row, int col, const Eigen::Vector3d& light, float* rgb)>;
std::vector<std::filesystem::path> WriteImages(const std::filesystem::path& dir, int width, int height,
                                               const std::vector<Eigen::Vector3d>& lights, const ColourFn& colour,
                                               const std::string& extension = ".exr");

// Images that are exactly `model` rendered at each light.
std::vector<std::filesystem::path> WriteModelImages(const std::filesystem::path& dir, const Model& model,
                                                    const std::vector<Eigen::Vector3d>& lights,
                                                    const std::string& extension = ".exr");

// Largest |a - b| between two models' renders over the given lights.
double MaxRenderDifference(const Model& a, const Model& b, const std::vector<Eigen::Vector3d>& lights);

}  // namespace ptm::test
