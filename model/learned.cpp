#include "model/learned.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "capture/base/error.h"
#include "model/basis.h"

namespace ptm {

Eigen::Vector2d Equidistant(const Eigen::Vector3d& l) {
  const double theta = std::acos(std::clamp(l.z(), -1.0, 1.0)), r = std::hypot(l.x(), l.y());
  return r > 1e-12 ? Eigen::Vector2d(l.x(), l.y()) * (theta / r) : Eigen::Vector2d(0, 0);
}

namespace {
double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}
}  // namespace

double AngleKernel(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double sigma) {
  const double theta = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / sigma;
  return std::exp(-0.5 * theta * theta);
}

Eigen::MatrixXd SaddleSolve(const std::vector<Eigen::Vector3d>& lights, double sigma,
                            double ridge) {
  const int n = static_cast<int>(lights.size()), t = kLearnedTrendTerms;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + t, n + t);
  double h[kMaxTerms];
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) m(i, k) = AngleKernel(lights[i], lights[k], sigma);
    m(i, i) += ridge;
    EvalBasis(Basis::kHsh4, lights[i], h);
    for (int j = 0; j < t; ++j) m(i, n + j) = m(n + j, i) = h[j];
  }
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + t, n);
  rhs.topRows(n).setIdentity();
  return m.fullPivLu().solve(rhs);
}

Eigen::VectorXd LightFeatures(const std::vector<Eigen::Vector3d>& lights, const Eigen::Vector3d& l,
                              double sigma) {
  const int n = static_cast<int>(lights.size());
  Eigen::VectorXd phi(n + kLearnedTrendTerms);
  for (int i = 0; i < n; ++i) phi[i] = AngleKernel(l, lights[i], sigma);
  double h[kMaxTerms];
  EvalBasis(Basis::kHsh4, l, h);
  for (int j = 0; j < kLearnedTrendTerms; ++j) phi[n + j] = h[j];
  return phi;
}

std::vector<Eigen::Vector2d> EquidistantHull(const std::vector<Eigen::Vector3d>& lights) {
  std::vector<Eigen::Vector2d> p;
  for (const Eigen::Vector3d& l : lights) p.push_back(Equidistant(l));
  if (p.size() < 3) return {};
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // Andrew's monotone chain, collinear points left out.
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k > 0 ? k - 1 : 0);
  double area = 0;
  for (size_t i = 0; i < hull.size(); ++i)
    area += Cross(Eigen::Vector2d(0, 0), hull[i], hull[(i + 1) % hull.size()]);
  if (hull.size() < 3 || area < 1e-9) return {};
  return hull;
}

namespace {
// The hull point nearest to `light`'s projection q, and whether q lies outside the hull.
bool NearestHullPoint(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& q,
                      Eigen::Vector2d* nearest, double* distance) {
  bool outside = false;
  *distance = 1e300;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - a;
    if (e.x() * (q - a).y() - e.y() * (q - a).x() < 0) outside = true;
    const double t = std::clamp((q - a).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
    const Eigen::Vector2d c = a + t * e;
    if ((q - c).norm() < *distance) *distance = (q - c).norm(), *nearest = c;
  }
  return outside;
}
}  // namespace

double HullDistance(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector3d& light) {
  if (hull.empty()) return 0;
  Eigen::Vector2d nearest;
  double distance = 0;
  return NearestHullPoint(hull, Equidistant(light.normalized()), &nearest, &distance) ? distance : 0;
}

Eigen::Vector3d HullLimit(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector3d& light,
                          double dmax) {
  if (hull.empty()) return light;
  const Eigen::Vector2d q = Equidistant(light);
  Eigen::Vector2d nearest(0, 0);
  double best = 0;
  const bool outside = NearestHullPoint(hull, q, &nearest, &best);
  if (!outside || best <= dmax) return light;
  const Eigen::Vector2d p = nearest + (dmax / best) * (q - nearest);
  const double r = p.norm(), theta = std::min(r, M_PI / 2 - 1e-3);
  const Eigen::Vector2d u = r > 1e-12 ? Eigen::Vector2d(p / r) : Eigen::Vector2d(0, 0);
  return Eigen::Vector3d(u.x() * std::sin(theta), u.y() * std::sin(theta), std::cos(theta));
}

void LearnedTables::Prepare() { hull = EquidistantHull(lights); }

bool IsLearnedKind(const std::string& name) { return name == "rbf" || name == "bilinear"; }

int LearnedTables::Features() const {
  return kind == "bilinear" ? grid * grid : Lights() + kLearnedTrendTerms;
}

Eigen::VectorXd LearnedTables::Features(const Eigen::Vector3d& l) const {
  return kind == "bilinear" ? GridFeatures(grid, l) : LightFeatures(lights, l, sigma);
}

Eigen::MatrixXd LearnedTables::FitMap() const {
  return kind == "bilinear" ? GridSolve(lights, grid, ridge) : SaddleSolve(lights, sigma, ridge);
}

void LearnedTables::Validate(const std::string& source) const {
  const size_t n = lights.size(), k = static_cast<size_t>(planes);
  auto bad = [&](const std::string& what) {
    throw InputError(source, "learned model tables: " + what);
  };
  if (!IsLearnedKind(kind)) bad("unknown kind");
  if (n < 4 || n > 4096)
    bad("training light count " + std::to_string(n) + " out of range (4..4096)");
  if (planes < 1 || planes > kMaxLearnedPlanes || k > 3 * n) bad("plane count out of range");
  if (kind == "bilinear" ? grid < 2 || grid > kMaxLearnedGrid : grid != 0)
    bad("grid size " + std::to_string(grid) + " out of range (2.." +
        std::to_string(kMaxLearnedGrid) + " for bilinear, none for rbf)");
  if (!(kind == "bilinear" || (sigma > 0 && sigma < 10)) || !(ridge >= 0 && ridge < 1e6) ||
      !(hull_limit_rad >= 0 && hull_limit_rad < 4))
    bad("sigma, ridge or hull limit out of range");
  for (const Eigen::Vector3d& l : lights)
    if (!l.allFinite() || std::abs(l.norm() - 1) > 1e-3)
      bad("a training light is not a unit vector");
  if (interp.size() != 3 * static_cast<size_t>(Features()) * (k + 1))
    bad("interpolation table size does not match");
  if (mean.size() != 3 * n || basis.size() != 3 * n * k) bad("mean or basis size does not match");
  if (luminance_ptm.size() != 6 * (k + 1)) bad("luminance map size does not match");
  for (const std::vector<float>* v : {&interp, &mean, &basis, &luminance_ptm})
    for (float x : *v)
      if (!std::isfinite(x)) bad("non-finite values");
}

void LearnedTables::LightWeights(const Eigen::Vector3d& light, float* w) const {
  const Eigen::Vector3d l = HullLimit(hull, light.normalized(), hull_limit_rad);
  const Eigen::VectorXd phi = Features(l);
  const int f = static_cast<int>(phi.size()), k1 = planes + 1;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < k1; ++k) {
      double s = 0;
      for (int j = 0; j < f; ++j)
        if (phi[j] != 0) s += phi[j] * interp[(static_cast<size_t>(c) * f + j) * k1 + k];
      w[c * k1 + k] = static_cast<float>(s);
    }
}

void LearnedTables::LuminancePtm(const float* coeffs, float* ptm6) const {
  const int k1 = planes + 1;
  for (int t = 0; t < 6; ++t) {
    const float* row = luminance_ptm.data() + t * k1;
    float s = row[0];
    for (int k = 0; k < planes; ++k) s += row[k + 1] * coeffs[k];
    ptm6[t] = s;
  }
}

}  // namespace ptm
