// Where `ptm fit` gets its images and lights: a capture manifest or an .lp file.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "capture/encoding.h"

namespace ptm {

struct FitInput {
  std::vector<std::filesystem::path> images;
  std::vector<Eigen::Vector3d> lights_in_object;
  // Lamp positions (object frame, object-plane pixels; docs/formats.md), per image when the
  // manifest has any; empty for an .lp.
  std::vector<std::optional<Eigen::Vector3d>> positions_in_object;
  std::vector<Eigen::Vector3d> spheres;  // (cx, cy, r) pixels of a manual capture's spheres.
  std::vector<double> powers;            // Per image when the manifest gives every light_power.
  std::optional<Encoding> encoding;      // The manifest's, when it states one (never for an .lp).
  std::vector<std::filesystem::path> valid_masks;  // Per image when the manifest has any ("": all valid).
};

// capture.json: lights in the object frame (see Capture::LightsInObject). .lp: names resolve
// against the .lp's folder, then by basename in `images_dir`; .lp files carry directions only.
// Throws InputError.
FitInput LoadFitInput(const std::filesystem::path& input, const std::filesystem::path& images_dir);

// The photographs' encoding by the rule every stage shares (capture/encoding_choice.h):
// `forced` (--encoding, "" for none), the files' tags, the manifest's, the Lambertian test
// (only when `matters`: the fit depends on it), else assumed. Warnings go to stderr. Throws
// UsageError for a bad `forced`, InputError where the files contradict the manifest.
Encoding ChooseEncoding(const FitInput& input, const std::string& forced, int depth, bool matters);

}  // namespace ptm
