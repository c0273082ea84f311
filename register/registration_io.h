// The register stage's files: registration.json (ours, versioned "ptmkit-registration" 1;
// docs/formats.md) and the manifest of the registered capture.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/manifest.h"
#include "register/register.h"

namespace ptm {

inline constexpr int kRegistrationFormatVersion = 1;

// The registration.json document. Paths are written relative to `out_dir` when possible.
nlohmann::json RegistrationJson(const RegisterResult& result, const Capture& capture,
                                const std::filesystem::path& capture_path,
                                const std::filesystem::path& out_dir, const RegisterOptions& options);

// What a reader of registration.json gets back.
struct RegistrationFileImage {
  std::string name;                 // File name of the original (and of the registered image).
  RegisterStatus status = RegisterStatus::kOk;
  std::string reason, method;
  cv::Matx33d reference_from_image = cv::Matx33d::eye();
  std::optional<double> turntable_deg;
  double score = 0;
  int iterations = 0;
};
struct RegistrationFile {
  int reference = 0;
  cv::Size size;
  std::optional<Eigen::Vector2d> center_px;
  std::vector<RegistrationFileImage> images;
};

// Throws InputError naming the file for bad JSON, another "format", a newer or unknown
// "format_version", or a malformed entry.
RegistrationFile ReadRegistration(const std::filesystem::path& path);

// The registered capture: every image that did not fail (nor is suspect, unless `keep_flagged`),
// its path out_dir/images/<name>, its light turned into the object frame (turntable:
// light_in_object = R(-angle) light_in_camera, turntable_deg the estimated angle); manual captures
// keep their lights. Each image's valid_mask is its registered mask (ImageRegistration::valid_mask;
// none before RunRegister wrote them), the encoding the one registration used
// (RegisterSummary::encoding, with why).
Capture RegisteredCapture(const Capture& capture, const RegisterResult& result,
                          const std::filesystem::path& out_dir, bool keep_flagged = false);

}  // namespace ptm
