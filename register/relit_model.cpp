#include "register/relit_model.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/base/error.h"

namespace ptm::reg {
namespace {
// An image whose light no other light resembles has a leverage near 1: leaving it out leaves
// nothing to predict it from, so its row keeps the plain fit (which includes itself).
constexpr double kMaxLeverage = 0.95;
constexpr double kMinSingularRatio = 1e-6;  // Lights this close to degenerate cannot be fitted.
constexpr double kMadToSigma = 1.4826;      // Robust sigma of a Gaussian from its median deviation.
constexpr float kSigmaFloor = 1e-3f;        // Residual sigma never below this (8-bit steps).
constexpr int kRobustPasses = 3;            // Fit, drop inconsistent samples, refit, ...
constexpr int kMinExtraSamples = 2;         // A robust pixel needs terms + this many samples.

void Basis(RelitBasis basis, const Eigen::Vector3d& l, double* w) {
  if (basis == RelitBasis::kQuadratic) {
    w[0] = l.x() * l.x(), w[1] = l.y() * l.y(), w[2] = l.x() * l.y(), w[3] = l.x(), w[4] = l.y(),
    w[5] = 1;
  } else {
    w[0] = 1, w[1] = l.x(), w[2] = l.y(), w[3] = l.z();
  }
}

float Median(std::vector<float>& v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Global bases: one weight matrix for every pixel; outliers from each image's residuals.
void PredictGlobal(const SampleMatrix& y, const std::vector<Eigen::Vector3d>& lights,
                   const PredictOptions& o, SampleMatrix* pred, UseMatrix* use) {
  const Eigen::MatrixXf w = LeaveOneOutWeights(lights, o.basis);
  *pred = y * w.transpose();
  const long p = y.rows(), m = y.cols();
  use->resize(p, m);
  cv::parallel_for_(cv::Range(0, static_cast<int>(m)), [&](const cv::Range& r) {
    std::vector<float> e(static_cast<size_t>(p));
    for (int k = r.start; k < r.end; ++k) {
      for (long q = 0; q < p; ++q) e[static_cast<size_t>(q)] = y(q, k) - (*pred)(q, k);
      std::vector<float> d = e;
      const float median = Median(d);
      for (float& v : d) v = std::abs(v - median);
      const float limit = static_cast<float>(o.outlier_sigmas * kMadToSigma) *
                          std::max(Median(d), kSigmaFloor);
      for (long q = 0; q < p; ++q)
        (*use)(q, k) = std::abs(e[static_cast<size_t>(q)] - median) <= limit;
    }
  });
}

// The 10 distinct entries of a a^T for a = (1, x, y, z), in the order of Unpack.
constexpr int kOuter = 10;
void Outer(const Eigen::Ref<const Eigen::Vector4d>& a, double* o) {
  for (int i = 0, e = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) o[e++] = a(i) * a(j);
}
Eigen::Matrix4d Unpack(const double* o) {
  Eigen::Matrix4d n;
  for (int i = 0, e = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j, ++e) n(i, j) = n(j, i) = o[e];
  return n;
}

// Robust: every pixel its own fit on its lit, consistent samples. The normal equations are
// sums of per-light outer products (computed once for all pixels), the leverages of the
// leave-one-out read off the inverse normal matrix: a few multiply-adds per sample, without
// branches (a sample's use is a 0/1 weight: shadows make the branches unpredictable).
void PredictRobust(const SampleMatrix& y, const std::vector<Eigen::Vector3d>& lights,
                   const PredictOptions& o, SampleMatrix* pred, UseMatrix* use) {
  const long p = y.rows(), m = y.cols();
  const size_t ms = static_cast<size_t>(m);
  std::vector<double> basis(ms * 4), outer(ms * kOuter);
  for (size_t k = 0; k < ms; ++k) {
    Basis(RelitBasis::kRobust, lights[k], &basis[k * 4]);
    Outer(Eigen::Map<const Eigen::Vector4d>(&basis[k * 4]), &outer[k * kOuter]);
  }
  pred->resize(p, m);
  use->resize(p, m);
  const size_t quartile = static_cast<size_t>(3 * m / 4);
  const double sigmas = o.outlier_sigmas, dark_fraction = o.dark_fraction;
  cv::parallel_for_(cv::Range(0, static_cast<int>(p)), [&](const cv::Range& r) {
    // Locals, so the stores into the outputs cannot alias them (uint8_t aliases everything).
    const double* const a = basis.data();
    const double* const products = outer.data();
    std::vector<float> sorted(ms);
    std::vector<double> weight(ms), fit(ms), sample(ms);
    for (int q = r.start; q < r.end; ++q) {
      const float* s = y.row(q).data();
      std::copy(s, s + m, sorted.begin());
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(quartile), sorted.end());
      const double dark = static_cast<float>(dark_fraction) * sorted[quartile];
      for (size_t k = 0; k < ms; ++k) sample[k] = s[k], weight[k] = sample[k] > dark ? 1 : 0;
      Eigen::Vector4d x = Eigen::Vector4d::Zero();
      Eigen::LDLT<Eigen::Matrix4d> ldlt;
      bool solved = false;
      for (int pass = 0; pass < kRobustPasses; ++pass) {
        double sums[kOuter] = {}, rhs[4] = {}, count = 0;
        for (size_t k = 0; k < ms; ++k) {
          const double wk = weight[k], ws = wk * sample[k];
          for (int e = 0; e < kOuter; ++e) sums[e] += wk * products[k * kOuter + e];
          for (int t = 0; t < 4; ++t) rhs[t] += ws * a[k * 4 + t];
          count += wk;
        }
        solved = count >= 4 + kMinExtraSamples;
        if (!solved) break;
        ldlt.compute(Unpack(sums));
        x = ldlt.solve(Eigen::Vector4d(rhs[0], rhs[1], rhs[2], rhs[3]));
        for (size_t k = 0; k < ms; ++k)
          fit[k] = a[k * 4] * x(0) + a[k * 4 + 1] * x(1) + a[k * 4 + 2] * x(2) + a[k * 4 + 3] * x(3);
        if (pass + 1 == kRobustPasses) break;
        double sum = 0;
        for (size_t k = 0; k < ms; ++k) sum += weight[k] * (sample[k] - fit[k]) * (sample[k] - fit[k]);
        const double limit = sigmas * std::max<double>(kSigmaFloor, std::sqrt(sum / (count - 4)));
        for (size_t k = 0; k < ms; ++k)
          weight[k] = sample[k] > dark && fit[k] > 0 && std::abs(sample[k] - fit[k]) <= limit ? 1 : 0;
      }
      float* out = pred->row(q).data();
      uint8_t* used = use->row(q).data();
      if (!solved) {
        std::fill(out, out + m, 0.0f);
        std::fill(used, used + m, uint8_t{0});
        continue;
      }
      // Leverage h = a^T N^-1 a, as the same 10 products of a with the symmetric inverse.
      const Eigen::Matrix4d inv = ldlt.solve(Eigen::Matrix4d::Identity());
      double w[kOuter];
      for (int i = 0, e = 0; i < 4; ++i)
        for (int j = i; j < 4; ++j) w[e++] = i == j ? inv(i, i) : inv(i, j) + inv(j, i);
      for (size_t k = 0; k < ms; ++k) {
        double h = 0;
        for (int e = 0; e < kOuter; ++e) h += w[e] * products[k * kOuter + e];
        const double left_out = (fit[k] - h * sample[k]) / (1 - h);
        const bool on = weight[k] > 0;
        out[k] = static_cast<float>(on && h < kMaxLeverage ? left_out : fit[k]);
        used[k] = on;
      }
    }
  });
}
}  // namespace

bool ParseRelitBasis(const std::string& text, RelitBasis* basis) {
  for (RelitBasis b : {RelitBasis::kRobust, RelitBasis::kLinear, RelitBasis::kQuadratic})
    if (text == ToString(b)) return *basis = b, true;
  return false;
}

std::string ToString(RelitBasis basis) {
  switch (basis) {
    case RelitBasis::kRobust: return "robust";
    case RelitBasis::kLinear: return "linear";
    case RelitBasis::kQuadratic: return "quadratic";
  }
  return "robust";
}

int RelitTerms(RelitBasis basis) { return basis == RelitBasis::kQuadratic ? 6 : 4; }

Eigen::MatrixXf LeaveOneOutWeights(const std::vector<Eigen::Vector3d>& lights, RelitBasis basis) {
  const int n = static_cast<int>(lights.size()), k = RelitTerms(basis);
  if (n < k + 1)
    throw NumericalError("relit model: " + std::to_string(n) + " images cannot support the " +
                         std::to_string(k) + "-term basis (need at least " +
                         std::to_string(k + 1) + ")");
  Eigen::MatrixXd a(n, k);
  for (int i = 0; i < n; ++i) {
    double w[6];
    Basis(basis, lights[static_cast<size_t>(i)], w);
    for (int t = 0; t < k; ++t) a(i, t) = w[t];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv(k - 1) < kMinSingularRatio * sv(0))
    throw NumericalError("relit model: the lights are degenerate for the " + std::to_string(k) +
                         "-term basis");
  const Eigen::MatrixXd u = svd.matrixU();
  const Eigen::MatrixXd hat = u * u.transpose();
  Eigen::MatrixXf w(n, n);
  for (int i = 0; i < n; ++i) {
    const double h = hat(i, i);
    for (int j = 0; j < n; ++j)
      w(i, j) = static_cast<float>(h > kMaxLeverage ? hat(i, j)
                                                    : (i == j ? 0.0 : hat(i, j) / (1 - h)));
  }
  return w;
}

void PredictSamples(const SampleMatrix& samples, const std::vector<Eigen::Vector3d>& lights,
                    const PredictOptions& options, SampleMatrix* prediction, UseMatrix* use) {
  if (options.basis == RelitBasis::kRobust) {
    if (samples.cols() < 4 + kMinExtraSamples)
      throw NumericalError("relit model: " + std::to_string(samples.cols()) +
                           " images are too few for the robust model (need 6)");
    PredictRobust(samples, lights, options, prediction, use);
  } else {
    PredictGlobal(samples, lights, options, prediction, use);
  }
}

}  // namespace ptm::reg
