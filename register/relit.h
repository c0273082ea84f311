// The provisional relit model: a low-order reflectance model fitted per pixel to the images
// registered so far (in the reference frame), evaluated at each image's own light to give the
// template that image is registered to. Moving shading and cast shadows are in the template
// (shading) or masked as outliers (shadows), so intensities can be compared directly.
//
// The prediction for image i leaves image i out (leave-one-out through the hat matrix, exact
// and as cheap as the fit itself), so an image's own misalignment is never in its template: a
// model that sees the image learns the misalignment and holds it in place. The models are in
// relit_model.h. Each image is aligned to its prediction by Gauss-Newton (align.h) or ECC; ECC
// here runs without its Gaussian pre-filter, which would blur the shadows just outside the mask
// into the compared pixels (measured: it triples the error).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "register/ecc.h"
#include "register/relit_model.h"
#include "register/turntable_model.h"

namespace ptm::reg {

struct RelitOptions {
  RelitBasis basis = RelitBasis::kRobust;
  int iterations = 6;            // Most outer iterations.
  double tolerance_px = 0.01;    // Stop when no image's corners move more (working pixels).
  double outlier_sigmas = 3;     // Residuals beyond this many robust sigmas are masked.
  bool gauss_newton = true;      // Align with align.h (else cv::findTransformECC).
  int align_steps = 2;           // Gauss-Newton steps per image per iteration.
  EccOptions ecc;                // ECC against each prediction (smoothing forced to 1, 1 level);
                                 // its motion when not turntable (affine, homography: ECC).
  bool turntable = true;         // Refit the turntable model each iteration (else free motion).
  bool turn_lights = true;       // Lights are in the camera frame: turn them by each angle.
  TurntableSolveOptions solve;   // For the turntable refits.
  bool quiet = false;            // No progress on stderr.
};

// One image's part in the refinement: in/out.
struct RelitImage {
  cv::Mat grey;                  // Working grey, image frame (CV_32F).
  Eigen::Vector3d light{0, 0, 1};  // Camera frame (turn_lights), else object frame.
  bool active = true;            // False: failed earlier; not used and not moved.
  cv::Matx33d reference_from_image = cv::Matx33d::eye();  // Working pixels.
  double angle_deg = 0;          // Turntable angle (turntable mode).
  bool converged = true;         // Its last ECC converged.
  std::string reason;            // Why not.
  double score = 0;              // Correlation with its last prediction.
  double residual_px = 0;        // Disagreement with the turntable model.
  double last_move_px = 0;       // Largest corner move of its last iteration.
  int iterations = 0;
};

struct RelitSummary {
  int iterations = 0;
  double last_update_px = 0;     // Working pixels.
  Eigen::Vector2d center_px{0, 0};  // Working pixels (turntable mode).
  std::string report;            // The last Ceres report.
};

// Where the scene does not turn (a static background): reference-frame pixels that the relit
// model explains clearly better with the images left unturned than turned. `mask`: the region
// to look in. Returns a CV_8U mask, 255 where static.
cv::Mat StaticRegion(const std::vector<RelitImage>& images, const cv::Mat& mask,
                     const RelitOptions& options);

// Refines the transforms of `images` in place. `mask`: CV_8U reference-frame region to use
// (non-zero), the working size. `center_px` (working pixels) starts the turntable model.
// `predictions`, when given, receives each image's last prediction (reference frame).
RelitSummary RefineRelit(std::vector<RelitImage>& images, int reference, const cv::Mat& mask,
                         Eigen::Vector2d center_px, const RelitOptions& options,
                         std::vector<cv::Mat>* predictions = nullptr);

// Another start for one image (turntable mode): the image turned by `angle_deg` about
// `center_px`, aligned by a few Gauss-Newton steps to its leave-one-out prediction from the
// other images at their current transforms, and how well it then matches (LitCorrelation).
struct AngleTrial {
  double angle_deg = 0;          // Where it ended.
  double correlation = -1;       // LitCorrelation at the end (-1: nothing to compare).
  cv::Matx33d reference_from_image = cv::Matx33d::eye();
};
std::vector<AngleTrial> TryAngles(const std::vector<RelitImage>& images, size_t which,
                                  const std::vector<double>& angles_deg, const cv::Mat& mask,
                                  const Eigen::Vector2d& center_px, const RelitOptions& options);

// The images `active` resampled (cubic, zero beyond their frames) into the reference frame at
// `pixels` (raster order, as cv::findNonZero gives them): one row per pixel, one column per image.
void SamplePixels(const std::vector<RelitImage>& images, const std::vector<size_t>& active,
                  const std::vector<cv::Point>& pixels, SampleMatrix* samples);

// The active images sampled at the reference-frame pixels they all cover (and `mask` allows),
// one row per pixel; `lights`, when given, their lights in the object frame (turned by each
// transform's rotation).
void SampleCommon(const std::vector<RelitImage>& images, const cv::Mat& mask, SampleMatrix* samples,
                  std::vector<Eigen::Vector3d>* lights);

// How well an image matches its prediction, honestly: the correlation of the image resampled
// into the reference frame with the prediction over every pixel the prediction lights (not
// shadowed) inside `mask` and the image's footprint, outliers included (the relit alignment's
// own score leaves its outliers out, so a wrong alignment can score well on what is left).
double LitCorrelation(const cv::Mat& grey, const cv::Matx33d& reference_from_image,
                      const cv::Mat& prediction, const cv::Mat& mask);

}  // namespace ptm::reg
