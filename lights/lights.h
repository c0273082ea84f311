// The lights stage: light directions from the highlights on one or more glossy reference
// spheres (docs/lights.md).
//
//   1. The spheres: hints from the manifest, or found in the per-pixel median of the images
//      (Hough candidates, kept when most images show a compact moving highlight inside).
//   2. The outline: a circle fitted to sub-pixel edge points of the median (or max) image.
//   3. Per image, the highlight: the blobs of (image - median) inside the disc; plateaus too large
//      to be a highlight are rejected; a weighted centroid, and a status.
//   4. The closed form: mirror reflection of the view vector at the centroid.
//   5. Ceres: the outline points and every highlight's pixels, jointly, with a robust loss; the
//      shared centre and radius and each light direction (with its lobe's height, background and
//      sharpness) are refined, and ceres::Covariance gives each direction an uncertainty.
//   6. Two or more spheres: the directions are combined and near-light positions triangulated.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/manifest.h"

namespace ptm {

enum class LightStatus {
  kOk,           // One clear highlight.
  kShadowed,     // A highlight much dimmer than the typical one (the lamp is partly blocked).
  kNoHighlight,  // Nothing on the sphere: no direction.
  kAmbiguous,    // Two or more comparable highlights: the strongest is reported.
  kSuspect,      // A direction exists but failed a self-check (the reason says which).
};
std::string ToString(LightStatus status);
bool ParseLightStatus(const std::string& text, LightStatus* status);

struct LightsOptions {
  std::vector<Eigen::Vector3d>
      spheres;                   // {cx, cy, r} hints (--sphere) used instead of the manifest's.
  double hint_tolerance_px = 2;  // A hint is refined only within max(this, the next) ...
  double hint_tolerance_fraction = 0.02;  // ... or this share of its radius (centre and radius).
  double rim_blur_px = 0;         // The lens' spread (Gaussian sigma, px) at the rim; 0: measured.
  std::vector<std::string> drop;  // Image file names left out of the stage (--drop).
  double min_ok_fraction = 0.5;   // Fewer `ok` images than this share: NumericalError.
  bool allow_behind = false;      // Lamps behind the object's plane (z <= 0) are not suspect.
  bool detect = false;            // Find spheres even when the manifest has hints.
  std::vector<cv::Rect> regions;  // Find spheres (hints or not), centres inside these (pixels).
  int max_spheres = 4;            // Most spheres detection keeps.
  double min_radius_px = 12;      // Smallest sphere detection looks for.
  double max_radius_px = 0;       // Largest (0: half the shorter image side).
  int detect_images = 64;         // Images (evenly spaced) detection decodes.
  double min_highlight_fraction =
      0.25;  // A sphere shows a highlight in at least this share of images.
  double min_highlight_contrast = 0.04;  // Least highlight peak above the median (full scale 1).
  double max_highlight_area =
      0.05;  // Blobs whose half-peak area is a larger share of the disc are not highlights.
  double ambiguous_ratio = 0.3;  // A second blob with this share of the first's energy: ambiguous.
  double shadowed_ratio = 0.25;  // A peak below this share of the typical peak: shadowed.
  bool refine = true;            // Ceres joint refinement (false: the closed form only).
  std::string loss = "huber";    // Robust loss of the refinement: huber | cauchy | none.
  double loss_scale = 2;         // Where the robust loss bends, in standard deviations.
  int supersample = 3;           // Sub-samples per pixel side in the highlight model.
  int max_iterations = 50;       // Ceres iterations per solve.
  bool keep_flagged =
      false;  // Also write shadowed, ambiguous and suspect images to capture.json / .lp.
  double min_parallax_deg = 0.5;  // Triangulate a light only when its rays differ by this much.
  bool overlays = true;           // Write DIR/overlays/.
  int threads = 0;                // Decoding and solver threads (0: all cores).
  bool quiet = false;             // No progress on stderr.

  // Throws UsageError naming the first bad option.
  void Check() const;
};

// A circle detection considered (no hints), with the evidence that scored it.
struct DetectionCandidate {
  Eigen::Vector3d geom{0, 0, 0};  // {cx, cy, r}, full-resolution pixels.
  double highlight_fraction = 0;  // Share of images with one compact highlight inside.
  double edge_support = 0;        // Share of the outline with a rim on the circle.
  double score = 0;               // Their product: the confidence.
  bool kept = false;
};

// What detection saw, for the overlays (empty when hints were used).
struct DetectionView {
  cv::Mat median;    // The per-pixel median of the detection stack (CV_32F, full scale 1).
  double scale = 1;  // Its pixels per full-resolution pixel.
  std::vector<DetectionCandidate> candidates;  // Best first.
};

// One sphere as fitted.
struct SphereFit {
  Eigen::Vector3d geom{0, 0, 0};         // Refined {cx, cy, r} in pixels (sphere_model.h).
  Eigen::Vector3d geom_closed{0, 0, 0};  // The closed-form circle fit.
  Eigen::Vector3d geom_sigma{0, 0, 0};   // One standard deviation of each, from the covariance.
  bool from_hint = false;                // The manifest's hint started it (else detection).
  Eigen::Vector3d hint{0, 0, 0};         // That hint, {cx, cy, r} (from_hint only).
  Eigen::Vector3d rim{0, 0, 0};          // The circle the rim model found (0 radius: none).
  bool hint_stands = false;              // The rim did not confirm the hint: its circle is used.
  std::string circle_note;               // Which circle is used and why.
  double blur_px = 0;                    // The lens' spread at the rim (measured or stated).
  int edge_points = 0;                   // Outline points used ...
  int edge_rays = 0;                     // ... of this many rays inside the image.
  double edge_rms_px = 0;                // Their RMS distance from the fitted outline.
  std::string composite = "images";      // What the outline was found in: images | hint.
  cv::Rect crop;                         // The region around it that was read from every image.
  double trust_px = 0;                   // Trust region half-width about the hint or outline.
  bool at_trust_edge = false;            // The outline or refinement wanted to leave it.
  double confidence = 0;                 // Detection's score (0 for a hint).
  bool suspect = false;                  // Failed a self-check: every light from it is suspect.
  std::string reason;                    // Why, when suspect.
};

// One sphere's evidence about one image's light.
struct SphereLight {
  LightStatus status = LightStatus::kNoHighlight;
  bool has_direction = false;
  Eigen::Vector2d highlight_px{0, 0};         // Where the refined light reflects (pixels).
  Eigen::Vector2d centroid_px{0, 0};          // The highlight's weighted centroid (closed form).
  Eigen::Vector3d direction{0, 0, 1};         // Refined light, camera frame.
  Eigen::Vector3d direction_closed{0, 0, 1};  // Closed form, camera frame.
  double uncertainty_deg = 0;                 // One standard deviation, largest axis.
  bool refined = false;                       // The refinement fitted it (else closed form).
  double peak = 0;                            // Highlight peak above the median (full scale 1).
  int saturated_px = 0;                       // Saturated pixels in the highlight.
  int blobs = 0;                              // Highlight-like blobs found.
  std::string reason;                         // Why the status is not ok (self-checks).
  bool by_hand = false;                       // The highlight or light came from the manifest.
};

struct ImageLight {
  std::filesystem::path path;
  LightStatus status = LightStatus::kNoHighlight;  // The best over the spheres.
  std::string reason;                              // Why the status is not ok, when known.
  bool by_hand = false;                            // A person gave this light or its highlight.
  bool has_direction = false;
  Eigen::Vector3d light_in_camera{0, 0, 1};  // Spheres with the best status, weighted by 1/sigma^2.
  double uncertainty_deg = 0;
  std::vector<SphereLight> spheres;         // One per sphere, in SphereFit order.
  std::optional<Eigen::Vector3d> position;  // Near light, triangulated (two or more spheres).
  double position_rms = 0;                  // RMS distance of the position from the rays.
  double parallax_deg = 0;                  // Largest angle between the per-sphere directions.
};

struct LightsSummary {
  int images = 0, spheres = 0;
  int ok = 0, shadowed = 0, no_highlight = 0, ambiguous = 0, suspect = 0;
  int by_hand = 0;    // Images whose light or highlight a person gave in the manifest.
  int dropped = 0;    // Images left out by --drop.
  int written = 0;    // Images with a light in capture.json and lights.lp.
  int positions = 0;  // Near-light positions triangulated.
  bool refined = false;
  std::string refine_report;  // Ceres' termination, iterations, costs.
  double mean_uncertainty_deg = 0, max_uncertainty_deg = 0;      // Over images with a direction.
  double mean_refine_change_deg = 0, max_refine_change_deg = 0;  // Closed form versus refined.
  std::string encoding;             // How the pixels were read as linear light, and why.
  double clip_level = 0;            // Code value (full scale 1) from which a pixel is clipped ...
  int clip_depth_levels = 0;        // ... this many levels below the bit depth's (saturation.h),
  std::string clip_note;            // ... and from what.
  double seconds_decode = 0;        // Summed over images (decoding only).
  double seconds_per_image_ms = 0;  // Highlight finding per image, excluding decoding.
  double seconds_detect = 0, seconds_outline = 0, seconds_highlights = 0;
  double seconds_refine = 0, seconds_covariance = 0, seconds_write = 0, seconds_total = 0;
  std::vector<std::string> warnings;
};

struct LightsResult {
  double focal_length_px = 0;  // 0: orthographic.
  cv::Size image_size;
  std::vector<SphereFit> spheres;
  std::vector<ImageLight> images;
  DetectionView detection;
  LightsSummary summary;
  // [sphere][image]: the grey crops (CV_32F, full scale 1) at SphereFit::crop, for overlays.
  std::vector<std::vector<cv::Mat>> crops;
};

// `capture` without the images named in `names` (file names, as --drop gives them). Throws
// UsageError for a name that is not in the capture.
Capture WithoutImages(const Capture& capture, const std::vector<std::string>& names);

// Finds the spheres and every image's light (the images of options.drop left out). Throws
// InputError for unreadable or inconsistent images, when no sphere is found (naming what was tried)
// and when no image has a highlight; NumericalError when the refinement fails.
LightsResult FindLights(const Capture& capture, const LightsOptions& options);

// The stage: reads `capture_path`, runs FindLights and writes into `out_dir` lights.json,
// lights.lp (camera frame), capture.json (lights filled in, image paths still pointing at the
// originals) and overlays/ (when asked), every file atomically.
LightsSummary RunLights(const std::filesystem::path& capture_path,
                        const std::filesystem::path& out_dir, const LightsOptions& options,
                        LightsResult* result = nullptr);

}  // namespace ptm
