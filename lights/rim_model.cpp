#include "lights/rim_model.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "capture/base/error.h"
#include "lights/image_stack.h"
#include "lights/outline.h"
#include "lights/rim_cells.h"

namespace ptm::lights {
namespace {

using rim::CellFit;
using rim::Geometry;
using rim::Layout;
using rim::Levels;
using rim::Pixels;
using rim::Weights;

constexpr double kMinBlurPx = 0.05, kMaxBlurPx = 6;
constexpr int kMaxSteps = 25;  // Gauss-Newton steps per fit.
constexpr int kRounds = 3;     // Fit, reweigh, choose the bins; again.
// A cell fitted this many times worse than its image's typical cell loses most of its weight.
constexpr double kCellScale = 3;
// Bins are kept within four robust deviations of the circle most of them agree on, within
// these bounds (as the outline's fine passes did: a sharp rim's points scatter by a few
// hundredths of a pixel, a displaced arc such as a chrome ball's floor reflection by 0.7-1).
constexpr double kMinBinScalePx = 0.3, kMaxBinScalePx = 1.5;
// The first search for each bin's edge, over the whole reach, uses this spread (px).
constexpr double kSearchBlurPx = 1;

double Band(const Geometry& geo) { return std::max(3.0, 3 * geo.Spread()); }

// The weighted residual vector of the layout's pixels at `geo`.
Eigen::VectorXd Residuals(const Pixels& g, const CameraModel& camera, const Geometry& geo,
                          const Layout& l, const Weights& w) {
  const CellFit s = rim::SolveCells(g, camera, geo, l, true);
  const size_t n = l.pixel.size();
  Eigen::VectorXd r(static_cast<long>(n * s.residual.size()));
  for (size_t k = 0; k < s.residual.size(); ++k)
    for (size_t q = 0; q < n; ++q)
      r[static_cast<long>(k * n + q)] =
          s.residual[k][q] * std::sqrt(w.cell[k][static_cast<size_t>(l.bin[q])]) / w.sigma[k];
  return r;
}

// The Jacobian of the weighted residuals of layout `l` by forward differences (first `params`
// of cx, cy, r, sigma); `r0` gets the residuals.
Eigen::MatrixXd Jacobian(const Pixels& g, const CameraModel& camera, const Geometry& geo,
                         const Layout& l, const Weights& w, int params, Eigen::VectorXd* r0) {
  *r0 = Residuals(g, camera, geo, l, w);
  Eigen::MatrixXd jac(r0->size(), params);
  for (int i = 0; i < params; ++i) {
    constexpr double h = 1e-3;
    Geometry plus = geo;
    plus.p[i] += h;
    jac.col(i) = (Residuals(g, camera, plus, l, w) - *r0) / h;
  }
  return jac;
}

// The geometry's covariance: the inverse of J^T J (weighted residuals are in deviations).
Eigen::Matrix3d Covariance(const Pixels& g, const CameraModel& camera, const Geometry& geo,
                           bool free_blur, int bins, const std::vector<bool>& use_bin,
                           const Weights& w) {
  const Layout l = rim::MakeLayout(g, camera, geo, Band(geo), bins, use_bin);
  if (l.pixel.empty()) return Eigen::Matrix3d::Zero();
  Eigen::VectorXd r0;
  const Eigen::MatrixXd jac = Jacobian(g, camera, geo, l, w, free_blur ? 4 : 3, &r0);
  const Eigen::MatrixXd info = jac.transpose() * jac;
  const Eigen::MatrixXd inverse = info.completeOrthogonalDecomposition().pseudoInverse();
  return inverse.topLeftCorner<3, 3>();
}

// Levenberg-Marquardt on the projected residuals (forward differences), over the bins in
// `use_bin`; the layout is renewed after every accepted step. Returns the steps taken.
int FitGeometry(const Pixels& g, const CameraModel& camera, bool free_blur, int bins,
                const std::vector<bool>& use_bin, const Weights& w, Geometry* geo) {
  const int params = free_blur ? 4 : 3;
  double mu = 1e-3;
  int steps = 0;
  for (; steps < kMaxSteps; ++steps) {
    const Layout l = rim::MakeLayout(g, camera, *geo, Band(*geo), bins, use_bin);
    if (l.pixel.empty()) break;
    Eigen::VectorXd r0;
    const Eigen::MatrixXd jac = Jacobian(g, camera, *geo, l, w, params, &r0);
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * r0;
    const double cost = r0.squaredNorm();
    bool accepted = false;
    double moved = 0;
    for (int tries = 0; tries < 8 && !accepted; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += mu * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd delta = -a.ldlt().solve(jtr);
      Geometry next = *geo;
      for (int i = 0; i < params; ++i) next.p[i] += delta[i];
      next.p[3] = std::clamp(next.p[3], kMinBlurPx, kMaxBlurPx);
      next.p[2] = std::max(2.0, next.p[2]);
      if (delta.allFinite() && Residuals(g, camera, next, l, w).squaredNorm() < cost) {
        moved = (next.p - geo->p).cwiseAbs().maxCoeff();
        *geo = next;
        mu = std::max(1e-7, mu / 3);
        accepted = true;
      } else {
        mu *= 10;
      }
    }
    if (!accepted || moved < 1e-3) return steps + 1;
  }
  return steps;
}

// Per image the pixels' noise (robust, at least the floor); per cell its weight.
Weights Reweight(const Pixels& g, const CameraModel& camera, const Geometry& geo, int bins,
                 double floor) {
  const Layout l = rim::MakeLayout(g, camera, geo, Band(geo), bins, {});
  const CellFit s = rim::SolveCells(g, camera, geo, l, true);
  Weights w = rim::UnitWeights(s.residual.size(), bins, 1);
  for (size_t k = 0; k < s.residual.size(); ++k) {
    std::vector<double> sum(static_cast<size_t>(bins), 0.0);
    for (size_t q = 0; q < s.residual[k].size(); ++q)
      sum[static_cast<size_t>(l.bin[q])] += s.residual[k][q] * s.residual[k][q];
    w.sigma[k] = std::max({floor, RobustSigma(s.residual[k]), 1e-9});
    for (size_t b = 0; b < sum.size(); ++b) {
      if (s.count[k][b] < rim::kMinCellPixels) continue;
      const double z = std::sqrt(sum[b] / s.count[k][b]) / w.sigma[k] / kCellScale;
      w.cell[k][b] = 1 / (1 + z * z);
    }
  }
  return w;
}

// One bin's edge: its offset from the outline with the rest held, and how clearly its step
// shows over the images.
struct BinEdge {
  bool inside = false;  // Its band lies in the crop and has pixels.
  double offset = 0;    // Signed, px (positive outside).
  double snr = 0;       // Root of the sum over images of (step / noise)^2, weighted.
  double contrast = 0;  // Largest |step| over the images.
};

// Whether bin b's ray, `reach` on either side of the outline, stays in the crop.
bool BinInside(const Pixels& g, const Geometry& geo, int b, int bins, double reach) {
  const double a = rim::BinAngle(b, bins);
  for (double rho : {geo.p[2] - reach, geo.p[2] + reach}) {
    const double x = geo.p[0] + rho * std::cos(a) - g.offset.x;
    const double y = geo.p[1] + rho * std::sin(a) - g.offset.y;
    if (!(x >= 0 && y >= 0 && x <= g.crop.width - 1 && y <= g.crop.height - 1)) return false;
  }
  return true;
}

// The offset of least cost on a grid over +-search, refined by a parabola.
double BestOffset(const Pixels& g, const CameraModel& camera, const Geometry& geo,
                  const std::vector<int>& px, double band, double search, double grid,
                  const Weights& w, int b) {
  const int n = std::max(1, static_cast<int>(search / grid));
  std::vector<double> cost;
  for (int i = -n; i <= n; ++i)
    cost.push_back(rim::BinCost(g, camera, geo, px, band, i * grid, w, b, nullptr));
  const int best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  double offset = (best - n) * grid;
  if (best > 0 && best + 1 < static_cast<int>(cost.size())) {
    const double c0 = cost[static_cast<size_t>(best - 1)], c1 = cost[static_cast<size_t>(best)],
                 c2 = cost[static_cast<size_t>(best + 1)];
    const double curvature = c0 - 2 * c1 + c2;
    if (curvature > 0) offset += 0.5 * grid * (c0 - c2) / curvature;
  }
  return offset;
}

std::vector<BinEdge> BinEdges(const Pixels& g, const CameraModel& camera, const Geometry& geo,
                              double search, double grid, int bins, const Weights& w) {
  const double band = search + Band(geo);
  const Layout all = rim::MakeLayout(g, camera, geo, band, bins, {});
  std::vector<std::vector<int>> pixels(static_cast<size_t>(bins));
  for (size_t q = 0; q < all.pixel.size(); ++q)
    pixels[static_cast<size_t>(all.bin[q])].push_back(all.pixel[q]);
  std::vector<BinEdge> edges(static_cast<size_t>(bins));
  for (int b = 0; b < bins; ++b) {
    BinEdge& e = edges[static_cast<size_t>(b)];
    const std::vector<int>& px = pixels[static_cast<size_t>(b)];
    e.inside = px.size() >= 12 && BinInside(g, geo, b, bins, Band(geo));
    if (!e.inside) continue;
    e.offset = BestOffset(g, camera, geo, px, band, search, grid, w, b);
    std::vector<Levels> levels;
    rim::BinCost(g, camera, geo, px, band, e.offset, w, b, &levels);
    double snr2 = 0;
    for (size_t k = 0; k < levels.size(); ++k) {
      snr2 += w.cell[k][static_cast<size_t>(b)] * std::pow(levels[k][1] / w.sigma[k], 2);
      e.contrast = std::max(e.contrast, std::abs(levels[k][1]));
    }
    e.snr = std::sqrt(snr2);
  }
  return edges;
}

// The point of bin b's ray where the outline model's signed distance is `offset`.
Eigen::Vector2d EdgePoint(const CameraModel& camera, const Geometry& geo, int b, int bins,
                          double offset) {
  const double a = rim::BinAngle(b, bins);
  const Eigen::Vector2d u(std::cos(a), std::sin(a));
  double rho = geo.p[2] + offset;
  for (int i = 0; i < 4; ++i) {  // Newton on rho; exact in one step when orthographic.
    const Eigen::Vector2d p = geo.p.head<2>() + rho * u, q = p + 1e-3 * u;
    const double f = OutlineResidual<double>(camera, geo.p.data(), p.x(), p.y()) - offset;
    const double slope =
        (OutlineResidual<double>(camera, geo.p.data(), q.x(), q.y()) - offset - f) / 1e-3;
    if (!(std::abs(slope) > 1e-6)) break;
    rho -= f / slope;
  }
  return geo.p.head<2>() + rho * u;
}

// The bins whose edges lie on the circle most of them agree on (least median, then Tukey
// within `max_scale`), as a mask; their points go to `points`, the circle to `circle`.
struct Agreement {
  std::vector<bool> use;
  std::vector<Eigen::Vector2d> points;
  Eigen::Vector3d circle{0, 0, 0};
  double rms = 0;
};

Agreement AgreeingBins(const std::vector<BinEdge>& edges, const CameraModel& camera,
                       const Geometry& geo, double min_snr, double max_scale) {
  const int bins = static_cast<int>(edges.size());
  std::vector<Eigen::Vector2d> points;
  std::vector<int> which;
  for (int b = 0; b < bins; ++b) {
    const BinEdge& e = edges[static_cast<size_t>(b)];
    if (!e.inside || e.snr < min_snr) continue;
    points.push_back(EdgePoint(camera, geo, b, bins, e.offset));
    which.push_back(b);
  }
  Agreement a;
  a.use.assign(static_cast<size_t>(bins), false);
  a.circle = geo.p.head<3>();
  if (points.size() < 12) return a;
  double median = 0;
  const Eigen::Vector3d near = LeastMedianCircle(points, geo.p.head<3>(), &median);
  const double scale = std::clamp(4 * 1.4826 * median, kMinBinScalePx, max_scale);
  std::vector<Eigen::Vector2d> kept;
  try {
    a.circle = FitCircleAnchored(points, near, scale, &kept);
  } catch (const NumericalError&) {
    return a;
  }
  double sum = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const double d = (points[i] - a.circle.head<2>()).norm() - a.circle.z();
    if (std::abs(d) >= scale) continue;
    a.use[static_cast<size_t>(which[i])] = true;
    a.points.push_back(points[i]);
    sum += d * d;
  }
  a.rms = a.points.empty() ? 0 : std::sqrt(sum / static_cast<double>(a.points.size()));
  return a;
}

void Count(const std::vector<BinEdge>& edges, const Agreement& a, double min_snr,
           RimModelFit* fit) {
  fit->bins_inside = fit->bins_with_rim = 0;
  std::vector<double> contrasts;
  for (size_t b = 0; b < edges.size(); ++b) {
    fit->bins_inside += edges[b].inside;
    fit->bins_with_rim += edges[b].inside && edges[b].snr >= min_snr;
    if (a.use[b]) contrasts.push_back(edges[b].contrast);
  }
  std::nth_element(contrasts.begin(), contrasts.begin() + static_cast<long>(contrasts.size() / 2),
                   contrasts.end());
  fit->contrast = contrasts.empty() ? 0 : contrasts[contrasts.size() / 2];
}

// What arcs of the rim share beyond its pixels' noise: the used bins in kArcs contiguous arcs
// (from the widest gap between them, so the arcs of a rim cut by the border stay whole), the
// circle refitted without each in turn, and the jackknife's covariance of those fits. A stand,
// a table edge, a reflected edge beside the rim or a pattern that bends a partial rim moves the
// circle by up to itself, and the fits without it show it; an error the whole rim shares alike
// (its profile's model) is not seen. Zero when there are too few bins to split.
constexpr int kArcs = 8;
// The 95% point of chi-squared over kArcs - 1 = 7 degrees of freedom, divided by 7.
constexpr double kChanceJackknife = 14.067 / 7;
Eigen::Matrix3d ArcJackknife(const Pixels& g, const CameraModel& camera, bool free_blur, int bins,
                             const std::vector<bool>& use_bin, const Weights& w,
                             const Geometry& geo) {
  std::vector<int> used;
  for (int b = 0; b < bins; ++b)
    if (use_bin[static_cast<size_t>(b)]) used.push_back(b);
  const size_t n = used.size();
  if (n < 3 * kArcs) return Eigen::Matrix3d::Zero();
  size_t first = 0;  // After the widest gap (bins are in angular order).
  int widest = used.front() + bins - used.back();
  for (size_t i = 1; i < n; ++i)
    if (used[i] - used[i - 1] > widest) widest = used[i] - used[i - 1], first = i;
  std::vector<Eigen::Vector3d> fits;
  for (int a = 0; a < kArcs; ++a) {
    std::vector<bool> keep = use_bin;
    for (size_t j = 0; j < n; ++j)
      if (static_cast<int>(j * kArcs / n) == a)
        keep[static_cast<size_t>(used[(first + j) % n])] = false;
    Geometry without = geo;
    FitGeometry(g, camera, free_blur, bins, keep, w, &without);
    fits.push_back(without.p.head<3>());
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& f : fits) mean += f / kArcs;
  Eigen::Matrix3d jack = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& f : fits) jack += (f - mean) * (f - mean).transpose();
  return jack * (kArcs - 1.0) / kArcs;
}

}  // namespace

RimModelFit FitRimModel(const std::vector<const cv::Mat*>& all_images, cv::Point offset,
                        const CameraModel& camera, const Eigen::Vector3d& start,
                        const RimModelOptions& o) {
  std::vector<const cv::Mat*> images;
  const int count = static_cast<int>(all_images.size());
  const int most = std::min(count, std::max(1, o.max_images));
  for (int k = 0; k < most; ++k)
    images.push_back(all_images[static_cast<size_t>(static_cast<long>(k) * count / most)]);
  RimModelFit fit;
  fit.images = static_cast<int>(images.size());
  const double reach = std::min(std::max(1.0, o.reach_px), 0.4 * start.z());
  const bool stated = o.blur_px > 0;
  Geometry geo;
  geo.p << start, stated ? o.blur_px : kSearchBlurPx;
  const Pixels g = rim::Gather(images, offset, camera, start,
                               std::min(0.7 * start.z(), 2 * reach + 3 * (kMaxBlurPx + 1)));
  auto images_of = [](const std::vector<const cv::Mat*>& v) {
    std::vector<cv::Mat> m;
    for (const cv::Mat* p : v) m.push_back(*p);
    return m;
  };
  const int bins = rim::BinCount(start.z(), o.bin_px);
  // Each bin's edge over the whole reach, in the median of the images (free of highlights,
  // which move, and of flare), else in their maximum (a dark ball whose background is lit in
  // some images only); and the circle most bins agree on: a stronger edge nearby (a chrome
  // ball's reflected window, a stand) takes a minority of the bins only.
  Agreement a;
  Weights w;
  for (const cv::Mat& composite : {MedianImage(images_of(images)), MaxImage(images_of(images))}) {
    const Pixels c = rim::Gather({&composite}, offset, camera, start, g.radius);
    w = Reweight(c, camera, geo, bins, o.noise_floor);
    for (std::vector<double>& cells : w.cell) std::fill(cells.begin(), cells.end(), 1.0);
    a = AgreeingBins(BinEdges(c, camera, geo, reach, 0.25, bins, w), camera, geo, o.min_snr,
                     2 * kMaxBinScalePx);
    if (a.points.size() >= 12) break;
  }
  if (a.points.size() < 12) return fit.geom = start, fit;
  w = rim::UnitWeights(images.size(), bins, 1);
  geo.p.head<3>() = a.circle;
  for (int round = 0; round < kRounds; ++round) {
    fit.iterations += FitGeometry(g, camera, !stated, bins, a.use, w, &geo);
    w = Reweight(g, camera, geo, bins, o.noise_floor);
    const std::vector<BinEdge> edges =
        BinEdges(g, camera, geo, std::min(Band(geo) - 1, 1.5 + 2 * geo.Spread()), 0.1, bins, w);
    a = AgreeingBins(edges, camera, geo, o.min_snr, kMaxBinScalePx);
    Count(edges, a, o.min_snr, &fit);
    fit.rms_px = a.rms;
    if (a.points.size() < 12) break;
  }
  fit.geom = geo.p.head<3>();
  fit.blur_px = geo.p[3];
  fit.edges = a.points;
  if (a.points.size() >= 12) {
    fit.covariance = Covariance(g, camera, geo, !stated, bins, a.use, w);
    // The jackknife includes the pixels' noise, which the covariance C states more precisely;
    // what it shows beyond it is added where it is more than chance: in C's whitened frame,
    // where the jackknife's eigenvalues are chi-squared over its kArcs - 1 degrees of freedom
    // when nothing is shared, those above its 95% point (2.01 for 7) add their excess over 1.
    const Eigen::LLT<Eigen::Matrix3d> llt(fit.covariance);
    if (llt.info() == Eigen::Success) {
      const Eigen::Matrix3d l = llt.matrixL();
      const Eigen::Matrix3d jack = ArcJackknife(g, camera, !stated, bins, a.use, w, geo);
      const Eigen::Matrix3d white = l.triangularView<Eigen::Lower>().solve(
          l.triangularView<Eigen::Lower>().solve(jack).transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(white);
      Eigen::Vector3d excess = Eigen::Vector3d::Zero();
      for (int i = 0; i < 3; ++i)
        if (eig.eigenvalues()[i] > kChanceJackknife) excess[i] = eig.eigenvalues()[i] - 1;
      fit.covariance += l * eig.eigenvectors() * excess.asDiagonal() *
                        eig.eigenvectors().transpose() * l.transpose();
    }
  }
  fit.converged = a.points.size() >= 12 && (fit.geom - start).cwiseAbs().maxCoeff() <= reach + 1;
  return fit;
}

}  // namespace ptm::lights
