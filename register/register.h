// The register stage: brings every photograph of a capture onto the reference image and turns
// every light into the object's frame (docs/register.md).
//
//   1. Every image as grey at the working scale; images without texture fail (the reference
//      failing is an error, any other image is reported and left out).
//   2. A start: identity, or the manifest's nominal turntable angles about the centre.
//   3. features: keypoints matched against the reference, RANSAC similarity/affine. Large motion
//      (any rotation) and ECC's start.
//   4. ecc: cv::findTransformECC of each image against the reference on an illumination-robust
//      representation (gradient magnitude of the log image), coarse to fine, masked. An image on
//      which ECC does not converge falls back to its feature transform (status "fallback").
//   5. turntable: one shared centre and one angle per image, jointly with Ceres from all the
//      evidence of 3 and 4.
//   6. relit: a low-order reflectance model fitted to the images registered so far predicts each
//      image under its own light (leaving that image out); each image is registered to its
//      prediction by ECC on intensities, shadows and other outliers masked; the turntable model
//      (or free transforms) is refitted to that evidence; repeated until nothing moves.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/manifest.h"
#include "register/ecc.h"
#include "register/features.h"
#include "register/prepare.h"
#include "register/turntable_model.h"
#include "register/valid_masks.h"

namespace ptm {

enum class RegisterStatus {
  kOk,        // Registered by the methods asked for.
  kFallback,  // A method did not converge; an earlier estimate was kept (the reason says which).
  kSuspect,   // Registered, but it failed a self-check (the reason says which); left out of
              // capture.json unless keep_flagged.
  kFailed,    // Not registered (the reason says why); left out of the outputs.
};
std::string ToString(RegisterStatus status);
bool ParseRegisterStatus(const std::string& text, RegisterStatus* status);

struct RegisterOptions {
  int reference = 0;                 // Index of the reference image in the manifest.
  std::string methods = "auto";      // Comma list of nominal, search, features, ecc, turntable,
                                     // relit; auto: turntable captures
                                     // search,features,turntable,relit,
                                     // manual ones features,ecc.
  reg::Motion motion = reg::Motion::kEuclidean;  // Free transform of ecc/relit without turntable.
  reg::Representation representation = reg::Representation::kGradient;  // What `ecc` compares.
  reg::EccOptions ecc;               // Pyramid levels, iterations, epsilon (ecc method).
  reg::FeatureOptions features;      // Detector, matching, RANSAC.
  reg::TurntableSolveOptions turntable;  // Robust loss, Ceres iterations, centre.
  std::optional<Eigen::Vector2d> center_px;  // Turntable centre (full pixels): the start, or
                                             // the answer with fix_center; default image centre.
  int relit_iterations = 16;         // Most outer relit iterations on the coarsest level, half
                                     // that on each finer one (each stops when nothing moves).
  int relit_fine_iterations = 3;     // ... on the finest level, when there are coarser ones.
  double relit_tolerance_px = 0.01;  // Stop when no image moves more (corners, full pixels).
  std::string relit_basis = "robust";  // robust | linear | quadratic (relit_model.h).
  int relit_levels = 4;              // Most pyramid levels of the relit refinement (coarse to
                                     // fine; none smaller than 48 px).
  std::string relit_align = "gn";    // Relit alignment: gn (Gauss-Newton, align.h) | ecc.
  int relit_steps = 2;               // Gauss-Newton steps per image per relit iteration (more
                                     // measured no better: each iteration re-predicts).
  double outlier_sigmas = 3;         // Relit residuals beyond this many robust sigmas are masked.
  std::string encoding = "auto";     // How 8/16-bit values encode light: srgb | linear |
                                     // "gamma G" (decoded to linear light first: the relit
                                     // model is in linear light), forced; auto: the files'
                                     // tags, else the manifest's, else the Lambertian test
                                     // after alignment (capture/encoding_choice.h).
  int work_size = 1024;              // Estimation at most this long a side (0: full size).
  int feature_size = 512;            // Keypoints on images at most this long a side (0: working).
  double min_contrast = 0.01;        // Texture below this: the image fails (prepare.h).
  double max_ecc_jump_px = 20;       // ECC moving corners further from its start: not converged.
  double max_nominal_gap_deg = 3;    // A feature match this far from the nominal angle is wrong.
  std::filesystem::path mask;        // Reference-frame mask (non-zero: the object) or empty.
  // The part of the scene that turns with the object (the turntable's top), a disc in reference
  // pixels: outside it nothing is the object. Restricts the estimation (as `mask`; no static
  // background is searched) and every image's validity mask. Empty: not given.
  std::optional<reg::Disc> disc;
  std::string interpolation = "cubic";  // Output resampling: linear | cubic | lanczos.
  int keep_decoded_mb = 1024;        // Keep decoded photographs for writing when they fit (else
                                     // decode them twice).
  double outlier_residuals = 4;      // Self-check: a final relit residual this many robust
                                     // sigmas above the capture's median is suspect.
  double max_model_residual_px = 0.5;  // Self-check: an image's own alignment this far (full px)
                                       // from the turntable model's is suspect.
  bool keep_flagged = false;         // Also write suspect images to capture.json.
  double min_ok_fraction = 0.5;      // Fewer ok images than this share: exit 3 (files written).
  bool overlays = true;              // Write DIR/overlays/.
  int threads = 0;                   // 0: all cores.
  bool quiet = false;                // No progress on stderr.

  // Throws UsageError naming the first bad option.
  void Check() const;
};

struct ImageRegistration {
  std::filesystem::path path;
  RegisterStatus status = RegisterStatus::kOk;
  std::string reason;                // Why fallback or failed (empty when ok).
  std::string notes;                 // What else did not work (e.g. features) when others did.
  std::string method;                // What produced the transform: "features+turntable+relit".
  cv::Matx33d reference_from_image = cv::Matx33d::eye();  // Full-size pixels.
  std::optional<double> turntable_deg;                    // Turntable model's angle.
  double score = 0;      // Correlation coefficient with its last ECC template (0: none ran).
  int iterations = 0;    // Relit outer iterations it took part in (ECC runs otherwise).
  int feature_matches = 0, feature_inliers = 0;
  double mismatch = 0;       // Self-check: 1 - correlation with its final relit prediction.
  double mismatch_ratio = 0;  // ... over the median of the images lit most like it.
  double search_margin = 0;  // Angle search: best score minus the runner-up's (0: no search).
  // Where it saw the object, in the reference frame (reg::ValidInReference): written by
  // RunRegister to DIR/masks/ (empty path: none written, a failed image).
  std::filesystem::path valid_mask;
  double valid_fraction = 0;  // Share of the reference frame valid in its mask.
  double residual_px = 0;  // RMS disagreement of its evidence with the turntable model.
  std::vector<cv::Point2f> inliers_image_px, inliers_reference_px;  // For overlays (working px).
};

struct RegisterSummary {
  int images = 0, ok = 0, fallback = 0, suspect = 0, failed = 0;
  int reference = 0;
  std::string methods;                      // As resolved.
  std::optional<Eigen::Vector2d> center_px;  // Turntable centre, full pixels.
  double working_scale = 1;
  int relit_iterations = 0;
  double relit_last_update_px = 0;          // Largest corner move of the last relit iteration.
  double static_fraction = 0;               // Share of the frame found not to turn (estimation).
  double static_fraction_masks = 0;         // ... at the final transforms, for the validity masks.
  std::string turntable_report;
  std::string search_report;                // The angle search's line (empty: none ran).
  std::string input = "linear";  // What the relit model decoded from: the encoding's name.
  Encoding encoding = Encoding::Linear();  // The photographs' encoding as used, with why.
  std::string encoding_report;             // How it was decided, and what the Lambertian test said.
  // Validity masks (RunRegister): the share of the reference frame valid in the least and the
  // mean registered image, and in every image of the registered capture at once.
  double valid_fraction_min = 0, valid_fraction_mean = 0, valid_fraction_common = 0;
  double seconds_read = 0, seconds_search = 0, seconds_features = 0, seconds_ecc = 0,
         seconds_turntable = 0, seconds_relit = 0, seconds_write = 0, seconds_masks = 0,
         seconds_overlays = 0, seconds_total = 0;
  std::vector<std::string> warnings;
  std::string unchecked_note;               // Said when the self-check could not look at images.
};

struct RegisterResult {
  cv::Size size;                           // Full image size.
  std::vector<ImageRegistration> images;   // In manifest order.
  RegisterSummary summary;
  std::vector<cv::Mat> working;            // Working grey images (image frames), for overlays.
  std::vector<cv::Mat> predictions;        // Relit predictions (reference frame) or empty.
  std::vector<cv::Mat> originals;          // Decoded photographs (empty: not kept).
  // The images' own validity masks (the manifest's; 255 valid, image frame, full size; empty:
  // every pixel), read and checked before anything else.
  std::vector<cv::Mat> input_masks;
  cv::Mat static_region;  // Working scale, reference frame, 255: static (or empty).
  // Each image's validity mask at the working scale (255: every full pixel in it valid), for the
  // overlays; empty for failed images and before RunRegister computed them.
  std::vector<cv::Mat> valid_working;
};

// Registers the images of `capture` in memory. Throws InputError for unreadable images, images
// of different sizes (naming both) and a reference that cannot be registered; NumericalError
// when the turntable model fails outright.
RegisterResult RegisterImages(const Capture& capture, const RegisterOptions& options);

// The stage: reads `capture_path`, registers, and writes into `out_dir` images/ (every
// registered image under its file name, same depth), capture.json (lights in the object frame,
// registered paths), overlays/ when asked and registration.json last, all atomically.
RegisterSummary RunRegister(const std::filesystem::path& capture_path,
                            const std::filesystem::path& out_dir, const RegisterOptions& options,
                            RegisterResult* result = nullptr);

}  // namespace ptm
