// The provisional relit model of the relit refinement (relit.h): from the images registered so
// far, sampled at the same reference-frame pixels, a prediction of every image under its own
// light that leaves that image out, and which of its samples the prediction can be trusted at.
//
//   robust     per pixel, (1, x, y, z) fitted to the samples that are lit and consistent: dark
//              samples (attached and cast shadows) and samples far from the fit (highlights,
//              shadow edges, misregistered edges) are dropped in three passes, as in robust
//              photometric stereo. Leave-one-out through the pixel's own hat matrix. The
//              default: the simulator measures it twice as accurate as the global models.
//   linear     one (1, x, y, z) fit for all pixels with the same lights (a shared
//              pseudo-inverse), all samples; outliers found from the residuals.
//   quadratic  the same with the PTM biquadratic (6 terms).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ptm::reg {

enum class RelitBasis { kRobust, kLinear, kQuadratic };
bool ParseRelitBasis(const std::string& text, RelitBasis* basis);
std::string ToString(RelitBasis basis);
int RelitTerms(RelitBasis basis);  // 4, 4, 6.

// Samples of m images at p pixels, one row per pixel (row-major: a pixel's samples together).
using SampleMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using UseMatrix = Eigen::Matrix<uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// W (m x m): prediction_i = sum_j W(i, j) image_j, leave-one-out (W(i, i) = 0), for the global
// bases. Throws NumericalError when the lights cannot support the basis.
Eigen::MatrixXf LeaveOneOutWeights(const std::vector<Eigen::Vector3d>& lights_in_object,
                                   RelitBasis basis);

struct PredictOptions {
  RelitBasis basis = RelitBasis::kRobust;
  double outlier_sigmas = 3;  // Samples further from the fit are not used (and not trusted).
  double dark_fraction = 0.15;  // Robust: samples below this share of the pixel's 75th
                                // percentile are shadowed.
  int threads = 1;
};

// Fills `prediction` (p x m) and `use` (p x m, 1 where the sample may be compared with its
// prediction). `lights_in_object`: one per column.
void PredictSamples(const SampleMatrix& samples, const std::vector<Eigen::Vector3d>& lights_in_object,
                    const PredictOptions& options, SampleMatrix* prediction, UseMatrix* use);

}  // namespace ptm::reg
