// The fit of a pixel that some photographs did not see (validity masks, capture/valid_mask.h):
// its own least squares over the samples it has, where every other pixel shares one light
// matrix. Such pixels are a few (the border of a registered turntable capture, what a
// person masked), so each solves its own normal equations (terms <= 16).
//
// A pixel whose valid samples cannot carry the basis is fitted with a lower order of it: the
// bases are nested (HSH-16 holds HSH-9 holds HSH-4 holds the constant; PTM holds the plane
// lu, lv, 1 and the constant), so a lower order is the same basis with the higher
// coefficients 0. An order is carried when the pixel has at least terms + 1 valid samples
// and their light matrix has a condition number under kMaxPixelCondition. A pixel with fewer
// than kMinValidSamples valid samples is left empty.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "fit/fitter.h"

namespace ptm {

inline constexpr int kMinValidSamples = 3;
inline constexpr double kMaxPixelCondition = 1e3;

// What became of one pixel.
struct MaskedPixel {
  int valid = 0;  // Samples it had.
  int terms = 0;  // Terms fitted (the basis's, fewer, or 0: empty).
};

class MaskedPixelFit {
 public:
  MaskedPixelFit(Basis basis, int images, const FitOptions& options);
  // samples[i * 3 + c] (RGB, or [i] for grey: `channels`) in the fit space, valid[i] != 0 where
  // image i saw the pixel, design[i * terms + k] the light matrix the pixel shares (its tile's),
  // levels[i] each sample's clip level (null: `clip_level` for all; censoring as the fit's,
  // per-channel models only, when `censor`). Writes the pixel's coefficients (Model layout,
  // planes x terms; zero beyond the order fitted and for an empty pixel) and, for factored
  // models, its chroma.
  MaskedPixel Fit(const float* samples, int channels, const uint8_t* valid, const float* design,
                  const float* levels, bool censor, float* coeffs, float* chroma) const;

 private:
  // The least-squares solve of one pattern of valid images on one light matrix: the order that
  // carries it (empty: none), its design rows and the factored normal equations.
  struct Solver {
    const float* design = nullptr;
    std::vector<uint8_t> valid;
    std::vector<int> order;
    Eigen::MatrixXd a;
    Eigen::LDLT<Eigen::MatrixXd> ldlt;
  };
  const Solver& SolverFor(const uint8_t* valid, const float* design,
                          const std::vector<int>& seen) const;

  Basis basis_;
  int images_, terms_;
  FitOptions options_;
  std::vector<std::vector<int>> orders_;  // Term subsets, the whole basis first.
};

}  // namespace ptm
