// Where `ptm fit` gets its images and lights: a capture manifest or an .lp file.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace ptm {

struct FitInput {
  std::vector<std::filesystem::path> images;
  std::vector<Eigen::Vector3d> lights_in_object;
};

// capture.json: lights in the object frame (see Capture::LightsInObject). .lp: names resolve
// against the .lp's folder, then by basename in `images_dir`. Throws InputError.
FitInput LoadFitInput(const std::filesystem::path& input, const std::filesystem::path& images_dir);

}  // namespace ptm
