// Gauss-Newton alignment of one image to its relit prediction, for the relit refinement: the
// image resampled into the reference frame, R(q) = image(T^-1 q), is brought onto the
// prediction P(q) by a small euclidean motion D of the reference frame (T <- D T) and an
// affine change of gain and offset, over the pixels the prediction can be trusted at:
//   min  sum_q ( (1 + a) R(D^-1 q) + b - P(q) )^2,
// linearised with the mean of both gradients (efficient second-order minimisation, Benhimane
// and Malis 2004) and iterated. It does what ECC does for this problem on the few pixels that
// matter, so it costs a fraction: one resampling and two gradients per step.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace ptm::reg {

struct AlignOptions {
  bool rotation = true;      // Euclidean (else translation only).
  int steps = 5;             // Most Gauss-Newton steps.
  double tolerance_px = 1e-3;  // Stop when the largest corner move of a step is below this.
};

struct AlignResult {
  bool converged = false;
  std::string reason;                                     // Why not.
  cv::Matx33d reference_from_image = cv::Matx33d::eye();  // The start when not converged.
  double score = 0;   // Correlation of R and P over the trusted pixels (at the last step).
  int steps = 0;
};

// `grey`: the image (CV_32F, its own frame); `prediction`: CV_32F reference frame; `trusted`:
// CV_8U reference frame (non-zero: compare there). `start`: reference_from_image.
AlignResult AlignToPrediction(const cv::Mat& grey, const cv::Mat& prediction,
                              const cv::Mat& trusted, const cv::Matx33d& start,
                              const AlignOptions& options);

}  // namespace ptm::reg
