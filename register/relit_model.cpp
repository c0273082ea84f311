#include "register/relit_model.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/error.h"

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

// Robust: every pixel its own fit on its lit, consistent samples.
void PredictRobust(const SampleMatrix& y, const std::vector<Eigen::Vector3d>& lights,
                   const PredictOptions& o, SampleMatrix* pred, UseMatrix* use) {
  const long p = y.rows(), m = y.cols();
  std::vector<Eigen::Vector4d> a(static_cast<size_t>(m));
  for (long k = 0; k < m; ++k) Basis(RelitBasis::kRobust, lights[static_cast<size_t>(k)], a[static_cast<size_t>(k)].data());
  pred->resize(p, m);
  use->resize(p, m);
  const size_t quartile = static_cast<size_t>(3 * m / 4);
  cv::parallel_for_(cv::Range(0, static_cast<int>(p)), [&](const cv::Range& r) {
    std::vector<float> sorted(static_cast<size_t>(m));
    std::vector<uint8_t> on(static_cast<size_t>(m));
    for (int q = r.start; q < r.end; ++q) {
      const float* s = y.row(q).data();
      std::copy(s, s + m, sorted.begin());
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(quartile), sorted.end());
      const float dark = static_cast<float>(o.dark_fraction) * sorted[quartile];
      for (long k = 0; k < m; ++k) on[static_cast<size_t>(k)] = s[k] > dark;
      Eigen::Matrix4d normal;
      Eigen::Vector4d x = Eigen::Vector4d::Zero();
      Eigen::LDLT<Eigen::Matrix4d> ldlt;
      bool solved = false;
      for (int pass = 0; pass < kRobustPasses; ++pass) {
        normal.setZero();
        Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
        int count = 0;
        for (long k = 0; k < m; ++k)
          if (on[static_cast<size_t>(k)]) {
            const Eigen::Vector4d& ak = a[static_cast<size_t>(k)];
            normal.noalias() += ak * ak.transpose();
            rhs += ak * s[k];
            ++count;
          }
        solved = count >= 4 + kMinExtraSamples;
        if (!solved) break;
        ldlt.compute(normal);
        x = ldlt.solve(rhs);
        if (pass + 1 == kRobustPasses) break;
        double sum = 0;
        for (long k = 0; k < m; ++k)
          if (on[static_cast<size_t>(k)]) {
            const double e = s[k] - a[static_cast<size_t>(k)].dot(x);
            sum += e * e;
          }
        const double limit = o.outlier_sigmas * std::max<double>(kSigmaFloor, std::sqrt(sum / (count - 4)));
        for (long k = 0; k < m; ++k) {
          const double fit = a[static_cast<size_t>(k)].dot(x);
          on[static_cast<size_t>(k)] = s[k] > dark && fit > 0 && std::abs(s[k] - fit) <= limit;
        }
      }
      for (long k = 0; k < m; ++k) {
        const Eigen::Vector4d& ak = a[static_cast<size_t>(k)];
        double fit = solved ? ak.dot(x) : 0;
        const bool used = solved && on[static_cast<size_t>(k)];
        if (used) {
          const double h = ak.dot(ldlt.solve(ak));
          if (h < kMaxLeverage) fit = (fit - h * s[k]) / (1 - h);
        }
        (*pred)(q, k) = static_cast<float>(fit);
        (*use)(q, k) = used;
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
