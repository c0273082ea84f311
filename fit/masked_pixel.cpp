#include "fit/masked_pixel.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "model/factoring.h"

namespace ptm {

MaskedPixelFit::MaskedPixelFit(Basis basis, int images, const FitOptions& options)
    : basis_(basis), images_(images), terms_(BasisTerms(basis)), options_(options) {
  auto range = [](int from, int to) {
    std::vector<int> r;
    for (int k = from; k < to; ++k) r.push_back(k);
    return r;
  };
  if (basis == Basis::kPtm) {
    orders_ = {range(0, 6), {3, 4, 5}, {5}};  // a0 lu^2 ... a3 lu, a4 lv, a5 1.
  } else {
    for (int t : {16, 9, 4, 1})
      if (t <= terms_) orders_.push_back(range(0, t));
  }
}

MaskedPixel MaskedPixelFit::Fit(const float* samples, int channels, const uint8_t* valid,
                                const float* design, const float* levels, bool censor,
                                float* coeffs, float* chroma) const {
  const int n = images_;
  const Factoring f = options_.factoring;
  const bool factored = f != Factoring::kRgb;
  const int planes = factored ? 1 : channels;
  std::fill_n(coeffs, static_cast<size_t>(planes) * terms_, 0.0f);
  std::vector<int> seen;
  for (int i = 0; i < n; ++i)
    if (valid[i]) seen.push_back(i);
  MaskedPixel result;
  result.valid = static_cast<int>(seen.size());
  const int m = result.valid;
  // The values fitted, per plane and valid sample: the channels, or the factored luminance.
  Eigen::MatrixXd y(m, planes);
  if (factored) {
    float sum[3] = {0, 0, 0}, mean[3] = {0, 0, 0}, lum;
    int count = 0;
    for (int j = 0; j < m; ++j) {
      const float* rgb = samples + static_cast<size_t>(seen[j]) * 3;
      float c[3];
      for (int k = 0; k < 3; ++k) mean[k] += rgb[k] / std::max(m, 1);
      if (!FactorColour(f, rgb, &lum, c)) continue;
      for (int k = 0; k < 3; ++k) sum[k] += c[k];
      ++count;
    }
    if (!options_.chroma_average) {
      if (!FactorColour(f, mean, &lum, chroma)) DefaultChroma(f, chroma);
    } else if (count > 0) {
      for (int k = 0; k < 3; ++k) chroma[k] = sum[k] / count;
    } else {
      DefaultChroma(f, chroma);
    }
    for (int j = 0; j < m; ++j) {
      const float* rgb = samples + static_cast<size_t>(seen[j]) * 3;
      float own[3];
      if (options_.refit)
        y(j, 0) = RefitLuminance(f, rgb, chroma);
      else
        y(j, 0) = FactorColour(f, rgb, &lum, own) ? lum : 0.0f;
    }
  } else {
    for (int j = 0; j < m; ++j)
      for (int c = 0; c < planes; ++c)
        y(j, c) = samples[static_cast<size_t>(seen[j]) * channels + c];
  }
  if (m < kMinValidSamples) return result;
  const Solver& solver = SolverFor(valid, design, seen);
  if (solver.order.empty()) return result;
  const int t = static_cast<int>(solver.order.size());
  const Eigen::MatrixXd& a = solver.a;
  for (int p = 0; p < planes; ++p) {
    Eigen::VectorXd target = y.col(p);
    Eigen::VectorXd x = solver.ldlt.solve(a.transpose() * target);
    // Censored samples (per-channel fits): "at least the clip level", an EM refit as the
    // shared pass does.
    if (!factored && censor) {
      for (int it = 0; it < options_.censor_iterations; ++it) {
        bool any = false;
        const Eigen::VectorXd predicted = a * x;
        for (int j = 0; j < m; ++j) {
          const double level = levels ? levels[seen[j]] : 1.0;
          if (y(j, p) < level) continue;
          target(j) = std::max(level, predicted(j)), any = true;
        }
        if (!any) break;
        x = solver.ldlt.solve(a.transpose() * target);
      }
    }
    for (int k = 0; k < t; ++k)
      coeffs[static_cast<size_t>(p) * terms_ + solver.order[k]] = static_cast<float>(x(k));
  }
  result.terms = t;
  return result;
}

const MaskedPixelFit::Solver& MaskedPixelFit::SolverFor(const uint8_t* valid, const float* design,
                                                        const std::vector<int>& seen) const {
  // Neighbouring pixels mostly share which images saw them and their tile: the last solve of
  // this thread is kept and reused for the same pattern.
  thread_local Solver last;
  thread_local const MaskedPixelFit* owner = nullptr;
  if (owner == this && last.design == design && last.valid.size() == static_cast<size_t>(images_) &&
      std::equal(last.valid.begin(), last.valid.end(), valid))
    return last;
  owner = this;
  last.design = design;
  last.valid.assign(valid, valid + images_);
  last.order.clear();
  const int m = static_cast<int>(seen.size());
  for (const std::vector<int>& order : orders_) {
    const int t = static_cast<int>(order.size());
    if (m < t + 1) continue;
    Eigen::MatrixXd a(m, t);
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < t; ++k)
        a(j, k) = design[static_cast<size_t>(seen[j]) * terms_ + order[k]];
    const Eigen::MatrixXd normal = a.transpose() * a;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(normal, Eigen::EigenvaluesOnly);
    const double lo = eigen.eigenvalues().minCoeff(), hi = eigen.eigenvalues().maxCoeff();
    if (!(lo > 0) || std::sqrt(hi / lo) > kMaxPixelCondition) continue;
    last.order = order;
    last.a = a;
    last.ldlt.compute(normal);
    break;
  }
  return last;
}

}  // namespace ptm
