#include "lights/rim_cells.h"

#include <algorithm>
#include <numbers>

namespace ptm::lights::rim {
namespace {

constexpr double kTableRange = 8;   // Beyond +-8 s the limb is sqrt(-u) or 0.
constexpr int kTablePerUnit = 256;  // Table samples per unit of d / s.
constexpr double kRidge = 1e-6;     // Relative ridge that keeps one-sided cells solvable.

// S(u) = int_{t<0} sqrt(-t) phi(u - t) dt, the limb blurred by a unit Gaussian, tabulated on
// [-kTableRange, kTableRange]. (The step is PixelStep's closed form.)
struct Tables {
  std::vector<double> limb;
  Tables() {
    const int n = static_cast<int>(2 * kTableRange * kTablePerUnit) + 1;
    limb.resize(static_cast<size_t>(n));
    constexpr double dt = 1.0 / 64;
    for (int i = 0; i < n; ++i) {
      const double u = -kTableRange + static_cast<double>(i) / kTablePerUnit;
      double sum = 0;  // Midpoint rule over t in [u - 9, min(0, u + 9)].
      for (double t = std::min(0.0, u + 9) - dt / 2; t > u - 9; t -= dt)
        sum += std::sqrt(-t) * std::exp(-0.5 * (u - t) * (u - t));
      limb[static_cast<size_t>(i)] = sum * dt / std::sqrt(2 * std::numbers::pi);
    }
  }
};

const Tables& GetTables() {
  static const Tables tables;
  return tables;
}

double Lookup(const std::vector<double>& table, double u) {
  const double x = (u + kTableRange) * kTablePerUnit;
  const double last = static_cast<double>(table.size() - 1);
  if (x <= 0) return table.front();
  if (x >= last) return table.back();
  const size_t i = static_cast<size_t>(x);
  const double f = x - static_cast<double>(i);
  return (1 - f) * table[i] + f * table[i + 1];
}

int BinOf(const Eigen::Vector2d& xy, const Eigen::Vector4d& p, int bins) {
  const double a = std::atan2(xy.y() - p[1], xy.x() - p[0]) + std::numbers::pi;
  return std::min(bins - 1, static_cast<int>(a / (2 * std::numbers::pi) * bins));
}

Eigen::LDLT<LevelsMatrix> Factor(const LevelsMatrix& ata) {
  return (ata + (kRidge * ata.trace() + 1e-12) * LevelsMatrix::Identity()).ldlt();
}

}  // namespace

Pixels Gather(const std::vector<const cv::Mat*>& images, cv::Point offset,
              const CameraModel& camera, const Eigen::Vector3d& start, double radius_px) {
  Pixels g;
  g.crop = images.front()->size();
  g.offset = offset;
  g.radius = radius_px;
  g.values.resize(images.size());
  g.has_invalid.assign(images.size(), false);
  for (int r = 0; r < g.crop.height; ++r) {
    for (int c = 0; c < g.crop.width; ++c) {
      const double x = c + offset.x, y = r + offset.y;
      if (std::abs(OutlineResidual<double>(camera, start.data(), x, y)) > radius_px) continue;
      g.xy.emplace_back(x, y);
      for (size_t k = 0; k < images.size(); ++k) {
        const float v = images[k]->at<float>(r, c);
        g.values[k].push_back(v);
        if (!std::isfinite(v)) g.has_invalid[k] = true;
      }
    }
  }
  return g;
}

int BinCount(double r, double bin_px) {
  return std::clamp(static_cast<int>(std::lround(2 * std::numbers::pi * r / bin_px)), 32, 720);
}

double BinAngle(int b, int bins) {
  return (b + 0.5) / bins * 2 * std::numbers::pi - std::numbers::pi;
}

Layout MakeLayout(const Pixels& g, const CameraModel& camera, const Geometry& geo, double band,
                  int bins, const std::vector<bool>& use_bin) {
  Layout l;
  l.bins = bins;
  l.band = band;
  for (size_t i = 0; i < g.xy.size(); ++i) {
    const double d = OutlineResidual<double>(camera, geo.p.data(), g.xy[i].x(), g.xy[i].y());
    if (std::abs(d) > band) continue;
    const int b = BinOf(g.xy[i], geo.p, bins);
    if (!use_bin.empty() && !use_bin[static_cast<size_t>(b)]) continue;
    l.pixel.push_back(static_cast<int>(i)), l.bin.push_back(b);
  }
  return l;
}

namespace {
// Antiderivatives of the unit Gaussian's CDF: F1 = int Phi, F2 = int F1.
double F1(double u) {
  return u * 0.5 * std::erfc(-u / std::numbers::sqrt2) +
         std::exp(-0.5 * u * u) / std::sqrt(2 * std::numbers::pi);
}
double F2(double u) {
  return 0.5 * ((u * u + 1) * 0.5 * std::erfc(-u / std::numbers::sqrt2) +
                u * std::exp(-0.5 * u * u) / std::sqrt(2 * std::numbers::pi));
}

// Below this a box is as thin as its variance says (its width's share of 1/12 joins the blur).
constexpr double kThinBoxPx = 0.05;
// The lens' spread is never taken below this (px): the boxes' closed forms divide by it.
constexpr double kMinLensPx = 0.02;
}  // namespace

double PixelStep(double x, double sigma, double nx, double ny) {
  double a = std::abs(nx), b = std::abs(ny);
  if (a < b) std::swap(a, b);
  double var = sigma * sigma;
  if (b < kThinBoxPx) var += b * b / 12, b = 0;
  const double sd = std::max(kMinLensPx, std::sqrt(var));
  if (std::abs(x) > (a + b) / 2 + 8 * sd) return x > 0 ? 1 : 0;
  if (b == 0) return sd / a * (F1((x + a / 2) / sd) - F1((x - a / 2) / sd));
  const double k = sd * sd / (a * b);
  return k * (F2((x + (a + b) / 2) / sd) - F2((x + (a - b) / 2) / sd) - F2((x - (a - b) / 2) / sd) +
              F2((x - (a + b) / 2) / sd));
}

Levels Basis(double d, double s, double h, double r, double nx, double ny) {
  const Tables& t = GetTables();
  const double u = d / s;
  // A disc's edge blurred is not a straight edge's: more of the kernel falls outside a convex
  // outline, so the blurred step is the straight one moved inward by s^2 / 2r (to first order
  // in s / r: 0.036 px for a 15 px ball behind a 1 px blur, its radius that much small). The
  // pixel's box is the trapezoid it shows along the edge's normal (PixelStep).
  const double lens = std::sqrt(std::max(0.0, s * s - kPixelVariance));
  const double e = PixelStep(d + (r > 0 ? s * s / (2 * r) : 0), lens, nx, ny);
  const double limb = u < -kTableRange ? std::sqrt(-u) : Lookup(t.limb, u);
  // sqrt(2 |d| / r) blurred is sqrt(2 s / r) S(u); scaled by its value at the band's inner end.
  Levels basis;
  basis << 1, e, d / h * e, limb * std::sqrt(s / h);
  return basis;
}

Weights UnitWeights(size_t images, int bins, double sigma) {
  Weights w;
  w.sigma.assign(images, sigma);
  w.cell.assign(images, std::vector<double>(static_cast<size_t>(bins), 1.0));
  return w;
}

CellFit SolveCells(const Pixels& g, const CameraModel& camera, const Geometry& geo, const Layout& l,
                   bool residuals) {
  const size_t n = l.pixel.size(), images = g.values.size(), bins = static_cast<size_t>(l.bins);
  std::vector<Levels> basis(n);
  std::vector<LevelsMatrix> ata(bins, LevelsMatrix::Zero());
  std::vector<int> all(bins, 0);
  const double s = geo.Spread();
  for (size_t q = 0; q < n; ++q) {
    const Eigen::Vector2d& xy = g.xy[static_cast<size_t>(l.pixel[q])];
    const Eigen::Vector2d n = (xy - geo.p.head<2>()).normalized();
    basis[q] = Basis(OutlineResidual<double>(camera, geo.p.data(), xy.x(), xy.y()), s, l.band,
                     geo.p[2], n.x(), n.y());
    ata[static_cast<size_t>(l.bin[q])] += basis[q] * basis[q].transpose();
    ++all[static_cast<size_t>(l.bin[q])];
  }
  std::vector<Eigen::LDLT<LevelsMatrix>> shared(bins);
  for (size_t b = 0; b < bins; ++b)
    if (all[b] >= kMinCellPixels) shared[b] = Factor(ata[b]);
  CellFit out;
  out.levels.assign(images, std::vector<Levels>(bins, Levels::Zero()));
  out.count.assign(images, all);
  std::vector<Levels> aty(bins);
  std::vector<LevelsMatrix> own(bins);
  for (size_t k = 0; k < images; ++k) {
    const std::vector<float>& v = g.values[k];
    std::fill(aty.begin(), aty.end(), Levels::Zero());
    if (g.has_invalid[k]) std::fill(own.begin(), own.end(), LevelsMatrix::Zero());
    if (g.has_invalid[k]) std::fill(out.count[k].begin(), out.count[k].end(), 0);
    for (size_t q = 0; q < n; ++q) {
      const float y = v[static_cast<size_t>(l.pixel[q])];
      const size_t b = static_cast<size_t>(l.bin[q]);
      if (!std::isfinite(y)) continue;
      aty[b] += basis[q] * y;
      if (g.has_invalid[k]) own[b] += basis[q] * basis[q].transpose(), ++out.count[k][b];
    }
    for (size_t b = 0; b < bins; ++b) {
      if (out.count[k][b] < kMinCellPixels) continue;
      out.levels[k][b] = g.has_invalid[k] ? Factor(own[b]).solve(aty[b]) : shared[b].solve(aty[b]);
    }
    if (!residuals) continue;
    std::vector<double>& r = out.residual.emplace_back(n, 0.0);
    for (size_t q = 0; q < n; ++q) {
      const float y = v[static_cast<size_t>(l.pixel[q])];
      const size_t b = static_cast<size_t>(l.bin[q]);
      if (std::isfinite(y) && out.count[k][b] >= kMinCellPixels)
        r[q] = basis[q].dot(out.levels[k][b]) - y;
    }
  }
  return out;
}

double BinCost(const Pixels& g, const CameraModel& camera, const Geometry& geo,
               const std::vector<int>& pixels, double band, double offset, const Weights& w,
               int bin, std::vector<Levels>* levels) {
  const double s = geo.Spread();
  std::vector<Levels> basis;
  basis.reserve(pixels.size());
  LevelsMatrix ata = LevelsMatrix::Zero();
  for (int i : pixels) {
    const Eigen::Vector2d& xy = g.xy[static_cast<size_t>(i)];
    const Eigen::Vector2d n = (xy - geo.p.head<2>()).normalized();
    basis.push_back(Basis(OutlineResidual<double>(camera, geo.p.data(), xy.x(), xy.y()) - offset, s,
                          band, geo.p[2], n.x(), n.y()));
    ata += basis.back() * basis.back().transpose();
  }
  if (levels) levels->assign(g.values.size(), Levels::Zero());
  if (pixels.size() < static_cast<size_t>(kMinCellPixels)) return 0;
  const Eigen::LDLT<LevelsMatrix> shared = Factor(ata);
  double cost = 0;
  for (size_t k = 0; k < g.values.size(); ++k) {
    LevelsMatrix own = LevelsMatrix::Zero();
    Levels aty = Levels::Zero();
    double yy = 0;
    int n = 0;
    for (size_t q = 0; q < pixels.size(); ++q) {
      const float y = g.values[k][static_cast<size_t>(pixels[q])];
      if (!std::isfinite(y)) continue;
      aty += basis[q] * y, yy += static_cast<double>(y) * y, ++n;
      if (g.has_invalid[k]) own += basis[q] * basis[q].transpose();
    }
    if (n < kMinCellPixels) continue;
    const LevelsMatrix& a = g.has_invalid[k] ? own : ata;
    const Levels x = g.has_invalid[k] ? Factor(own).solve(aty) : shared.solve(aty);
    if (levels) (*levels)[k] = x;
    const double rss = std::max(0.0, yy - 2 * x.dot(aty) + x.dot(a * x));
    cost += w.cell[k][static_cast<size_t>(bin)] * rss / (w.sigma[k] * w.sigma[k]);
  }
  return cost;
}

}  // namespace ptm::lights::rim
