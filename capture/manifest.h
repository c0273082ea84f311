// The capture manifest (capture.json): which images, lit from where, in which frame.
// Versioned ("format": "ptmkit-capture", "format_version": 1); docs/formats.md describes it.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "capture/encoding.h"

namespace ptm {

inline constexpr int kCaptureFormatVersion = 1;

enum class CaptureKind { kManual, kTurntable };

struct CaptureImage {
  std::filesystem::path path;                      // Absolute once read; relative in the file.
  std::optional<Eigen::Vector3d> light_in_camera;  // Where the lamp was, camera frame.
  std::optional<Eigen::Vector3d> light_in_object;  // What the fit needs (turntable undone).
  // A lamp at a finite distance (docs/formats.md): where it was, in pixels of the object plane,
  // relative to the plane's point under the image centre ((w - 1) / 2, (h - 1) / 2), x right,
  // y up, z toward the camera. Its direction at that point is the light above, when absent.
  std::optional<Eigen::Vector3d> light_position_in_camera;
  std::optional<Eigen::Vector3d> light_position_in_object;  // The same, turntable undone.
  std::optional<double> light_power;  // The lamp's relative power, when known (a calibrated dome).
  std::optional<double> turntable_deg;             // Object rotation about the view axis, CCW.
  std::optional<double> arc_elevation_deg;         // Elevation of the lamp on its arc.
  // Overrides for `ptm lights`, given by a person when one light comes out wrong:
  std::optional<Eigen::Vector2d> highlight_px;  // The highlight on a sphere (pixels), by hand.
  bool light_by_hand = false;  // light_in_camera is a person's: ptm lights keeps it as it is.
  // Where this image saw the object (non-zero pixels valid), an 8-bit image of the image's
  // size; empty: the capture's valid_mask, else every pixel. Not register's object mask.
  std::filesystem::path valid_mask;
};

// A hint for the lights stage: where a reflective sphere is, in reference-image pixels.
struct SphereHint {
  Eigen::Vector2d center_px{0, 0};
  double radius_px = 0;
};

struct Capture {
  CaptureKind kind = CaptureKind::kManual;
  std::vector<CaptureImage> images;
  std::vector<SphereHint> spheres;       // Optional hints for `ptm lights`.
  std::optional<double> focal_length_px; // Perspective sphere model when known.
  // Positions may be written in millimetres ("position_units": "mm") with the size of a pixel
  // on the object plane ("pixel_size_mm"); they are read into pixels, and written in pixels.
  std::optional<double> pixel_size_mm;
  std::string notes;                     // Free text carried along (which stage wrote it).
  // How the images' values encode light (capture/encoding.h); absent in manifests written
  // before it was recorded: the stages then decide it from the files (and say it is assumed).
  std::optional<Encoding> encoding;
  std::filesystem::path valid_mask;      // Valid pixels of every image without its own; empty: all.

  // The light each image is fitted with: light_in_object when known; for a manual capture
  // (camera and object frames coincide) light_in_camera. Throws InputError naming the image
  // when neither applies. `source` names the manifest in messages.
  std::vector<Eigen::Vector3d> LightsInObject(const std::string& source) const;
  // The lamp position each image is fitted with (pixels, object frame; see CaptureImage), or
  // none for a distant light. Throws InputError for a turntable capture whose camera-frame
  // positions were not turned into the object frame (run `ptm register`).
  std::vector<std::optional<Eigen::Vector3d>> LightPositionsInObject(const std::string& source) const;
  bool HasLightPositions() const;
  // Whether any image has a validity mask (its own or the capture's).
  bool HasValidMasks() const;
  // The validity mask of image i: its own, else the capture's, else empty (every pixel).
  std::filesystem::path ValidMaskOf(size_t i) const;
};

// Reads and validates capture.json; image paths come back absolute (resolved against the
// manifest's folder). Throws InputError naming the file for bad JSON, a wrong "format", an
// unknown or newer "format_version", a missing image list or a malformed light.
Capture ReadCapture(const std::filesystem::path& path);

// Writes atomically; image paths are written relative to the manifest's folder when possible.
void WriteCapture(const std::filesystem::path& path, const Capture& capture);

std::string ToString(CaptureKind kind);

}  // namespace ptm
