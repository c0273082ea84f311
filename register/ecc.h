// ECC (Evangelidis and Psarakis 2008, cv::findTransformECC), coarse to fine over a pyramid,
// with a mask on the moving side. Conventions: the `fixed` image is in its own frame (an
// image to register), the `moving` image is in the reference frame, and the transform found
// is reference_from_image: moving(T x) ~ fixed(x), with an affine change of gain and offset
// absorbed by the correlation coefficient.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace ptm::reg {

enum class Motion { kTranslation, kEuclidean, kAffine, kHomography };
std::string ToString(Motion m);
bool ParseMotion(const std::string& text, Motion* m);
int ToOpenCv(Motion m);  // cv::MOTION_*.

struct EccOptions {
  Motion motion = Motion::kEuclidean;  // Degrees of freedom of the transform.
  int pyramid_levels = 3;              // Levels (1: full working size only); each halves the size.
  int iterations = 100;                // Most ECC iterations per level.
  double epsilon = 1e-6;               // Stop when the correlation improves by less.
  int smoothing = 5;                   // Gaussian filter size ECC applies to both images (odd).
};

struct EccResult {
  bool converged = false;
  std::string reason;                              // Why not (OpenCV's message, or a check).
  cv::Matx33d reference_from_image = cv::Matx33d::eye();  // Unchanged start when not converged.
  double score = 0;                                // Correlation coefficient at the finest level.
  int levels_run = 0;
};

// `fixed`, `moving`: CV_32F, any sizes; `moving_mask`: CV_8U of moving's size or empty.
// `start`: the initial reference_from_image in these images' pixels.
EccResult RunEcc(const cv::Mat& fixed, const cv::Mat& moving, const cv::Mat& moving_mask,
                 const cv::Matx33d& start, const EccOptions& options);

}  // namespace ptm::reg
