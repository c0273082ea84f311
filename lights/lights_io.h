// The lights stage's files: lights.json (ours, versioned; docs/lights.md), the .lp entries and
// the manifest with the lights filled in.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/lp.h"
#include "capture/manifest.h"
#include "lights/lights.h"

namespace ptm {

// 2: status "suspect" with a "reason", by-hand lights, trust regions (version 1 still reads).
inline constexpr int kLightsFormatVersion = 2;

// The lights.json document. Image paths are written relative to `out_dir` when possible.
nlohmann::json LightsJson(const LightsResult& result, const Capture& capture,
                          const std::filesystem::path& capture_path,
                          const std::filesystem::path& out_dir, const LightsOptions& options);

// What a reader of lights.json gets back (the per-image essentials).
struct LightsFileImage {
  std::string path;
  LightStatus status = LightStatus::kNoHighlight;
  std::string reason;  // Why the status is not ok (empty when ok or unknown).
  std::optional<Eigen::Vector3d> light_in_camera;
  std::optional<Eigen::Vector3d> position;
  double uncertainty_deg = 0;  // NaN when unknown.
};
struct LightsFile {
  int spheres = 0;
  std::vector<LightsFileImage> images;
};

// Throws InputError naming the file for bad JSON, another "format", a newer or unknown
// "format_version", or a malformed entry.
LightsFile ReadLightsJson(const std::filesystem::path& path);

// The input manifest with each written image's light_in_camera set (and light_in_object for
// manual captures; turntable captures leave it to `ptm register` and drop any stale one).
// Images without a direction, and flagged ones unless `keep_flagged`, are left out; their
// paths go to `dropped`. Sphere hints become the fitted spheres.
Capture CaptureWithLights(const Capture& capture, const LightsResult& result, bool keep_flagged,
                          std::vector<std::string>* dropped);

// One .lp entry per image of `capture` (its camera-frame light), named by its path relative to
// `lp_dir` when that resolves (ResolveLpImage), else absolute.
std::vector<LpEntry> LpEntries(const Capture& capture, const std::filesystem::path& lp_dir);

}  // namespace ptm
