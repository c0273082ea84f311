// The turntable model: one rotation centre shared by every image and one angle per image,
// estimated jointly with Ceres from all the pairwise evidence. It has 2 + N - 1 unknowns where
// free transforms would have 3 (N - 1), so every image's angle is pinned by the centre that all
// the others agree on.
//
// Evidence comes in two kinds, both as point correspondences in working pixels:
//   * pairs: pixel pa of image a and pixel pb of image b see the same object point (feature
//     matches; b is often the reference, whose angle is 0);
//   * to-model: pixel p of image i lies at q in the frame of a provisional model (relit ECC).
//     That frame may have drifted from the reference's by a small euclidean offset G, which is
//     estimated too (the reference's own evidence pins it) and then left out of the answer.
// Residuals are in pixels divided by each piece's sigma, under a robust loss, so a static
// background (matches that do not turn) and wrong matches do not pull the estimate.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ptm::reg {

struct PairEvidence {
  int a = 0, b = 0;                     // Image indices.
  std::vector<cv::Point2d> pa, pb;      // Same length.
  double sigma_px = 1;                  // Expected error of one correspondence.
};

struct ModelEvidence {
  int image = 0;
  std::vector<cv::Point2d> p, q;  // p in image `image`, q in the model frame.
  double sigma_px = 0.05;
};

struct TurntableSolveOptions {
  std::string loss = "cauchy";      // Robust loss: cauchy | huber | none.
  double loss_scale = 2;            // Where the loss bends, in sigmas.
  int max_iterations = 100;         // Ceres iterations.
  bool fix_center = false;          // Keep the initial centre.
  double center_prior_px = 1000;    // Weak prior on the initial centre (keeps tiny angles posed).
  int threads = 1;
};

struct TurntableFit {
  bool usable = false;
  std::string report;                   // Ceres' brief report.
  Eigen::Vector2d center_px{0, 0};
  std::vector<double> angles_deg;       // One per image; the reference's is 0.
  std::vector<bool> constrained;        // Had evidence (else the initial angle is kept).
  std::vector<double> rms_px;           // Per image: RMS residual of its evidence, pixels.
  Eigen::Vector3d model_offset{0, 0, 0};  // G: angle (degrees) about the starting centre, tx, ty.
};

// `angles_deg` and `center_px` start the solve. Throws NumericalError when Ceres fails outright.
TurntableFit FitTurntable(int reference, const Eigen::Vector2d& center_px,
                          const std::vector<double>& angles_deg,
                          const std::vector<PairEvidence>& pairs,
                          const std::vector<ModelEvidence>& to_model,
                          const TurntableSolveOptions& options);

// Throws UsageError for an unknown loss.
void CheckTurntableOptions(const TurntableSolveOptions& options);

}  // namespace ptm::reg
