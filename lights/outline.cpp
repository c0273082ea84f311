#include "lights/outline.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "lights/image_stack.h"

namespace ptm::lights {
namespace {

constexpr double kStepPx = 0.25;    // Profile sampling step along a ray.
constexpr double kMinWindowPx = 3;  // Narrowest profile window (half-width) a ray is read over.
// The fine passes' Tukey scale: four robust deviations of the rim points, within these bounds
// (a sharp rim's points scatter by a few hundredths of a pixel; a noisy one by a few tenths;
// a systematically displaced arc, such as a chrome ball's floor reflection, by 0.7-1 px).
constexpr double kMinFineScalePx = 0.3;
constexpr double kMaxFineScalePx = 1.5;
constexpr int kLeastMedianTrials = 300;  // Triples tried by LeastMedianCircle.
// How much more rim another composite must show than the first (the median) to be used.
constexpr double kFirstCompositePreference = 1.5;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

struct RayEdge {
  bool found = false;
  double radius = 0, contrast = 0;
};

// The profile along one ray, r - w to r + w in kStepPx steps; false when it leaves the image.
bool Profile(const Composite& comp, const Eigen::Vector3d& geom, double angle, double w,
             std::vector<double>* f) {
  const double dx = std::cos(angle), dy = std::sin(angle);
  const int n = static_cast<int>(std::ceil(2 * w / kStepPx)) + 1;
  f->resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double r = geom.z() - w + j * kStepPx;
    const double x = geom.x() + r * dx - comp.offset.x, y = geom.y() + r * dy - comp.offset.y;
    if (!SampleBilinear(comp.image, x, y, &(*f)[static_cast<size_t>(j)])) return false;
  }
  return true;
}

// Least-squares line through (t_j, f_j) for the samples with t in [lo, hi]: {value at 0, slope}.
Eigen::Vector2d Line(const std::vector<double>& f, double t0, double lo, double hi) {
  double n = 0, st = 0, sf = 0, stt = 0, stf = 0;
  for (size_t j = 0; j < f.size(); ++j) {
    const double t = t0 + static_cast<double>(j) * kStepPx;
    if (t < lo - 1e-9 || t > hi + 1e-9) continue;
    n += 1, st += t, sf += f[j], stt += t * t, stf += t * f[j];
  }
  const double det = n * stt - st * st;
  if (n < 2 || std::abs(det) < 1e-12) return {n > 0 ? sf / n : 0, 0};
  return {(stt * sf - st * stf) / det, (n * stf - st * sf) / det};
}

// Rough edge (first pass): the halfway crossing with the steepest step within r +- w, levels
// the medians of the profile's ends.
RayEdge CrossingEdge(const std::vector<double>& f, double w) {
  const int n = static_cast<int>(f.size());
  std::vector<double> inside, outside;
  for (int j = 0; j < n; ++j) {
    const double t = -w + j * kStepPx;
    if (t <= -w / 2) inside.push_back(f[static_cast<size_t>(j)]);
    if (t >= w / 2) outside.push_back(f[static_cast<size_t>(j)]);
  }
  RayEdge edge;
  const double in = Median(inside), out = Median(outside);
  edge.contrast = out - in;
  const double mid = (in + out) / 2;
  double best_step = 0;
  for (int j = 0; j + 1 < n; ++j) {
    const double a = f[static_cast<size_t>(j)] - mid, b = f[static_cast<size_t>(j) + 1] - mid;
    if ((a < 0) == (b < 0) || a == b) continue;
    const double step = std::abs(b - a);
    // The crossing must go the way the levels do (dark to bright when out > in).
    if ((b - a) * edge.contrast <= 0 || step <= best_step) continue;
    best_step = step;
    edge.radius = -w + (j + a / (a - b)) * kStepPx;
    edge.found = true;
  }
  return edge;
}

// Fine edge: the area under the profile normalised between straight-line inside and outside
// levels. For a step blurred by any symmetric kernel (pixel integration, bilinear sampling)
// the area puts the edge exactly where the step is, where a halfway crossing between samples
// is off by up to 0.08 px depending on the edge's sub-pixel phase; fitted lines keep a sloping
// background from biasing the levels. Needs the edge within w / 2 - 0.5 of r.
RayEdge AreaEdge(const std::vector<double>& f, double w) {
  RayEdge edge;
  const Eigen::Vector2d in = Line(f, -w, -w, -w / 2), out = Line(f, -w, w / 2, w);
  edge.contrast = out(0) - in(0);
  if (edge.contrast == 0) return edge;
  double area = 0;
  for (size_t j = 0; j < f.size(); ++j) {
    const double t = -w + static_cast<double>(j) * kStepPx;
    if (t < -w / 2 - 1e-9 || t > w / 2 + 1e-9) continue;
    const double lo = in(0) + in(1) * t, hi = out(0) + out(1) * t;
    const double phi = std::clamp((f[j] - lo) / (hi - lo), -0.5, 1.5);
    const bool end = std::abs(std::abs(t) - w / 2) < 1e-9;
    area += (end ? 0.5 : 1.0) * phi * kStepPx;  // Trapezoid rule.
  }
  edge.radius = w / 2 - area;
  edge.found = std::abs(edge.radius) <= w / 2 - 0.5;
  return edge;
}

double RmsAbout(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector3d& geom,
                std::vector<double>* residuals) {
  residuals->clear();
  double sum = 0;
  for (const Eigen::Vector2d& p : pts) {
    const double r = (p - geom.head<2>()).norm() - geom.z();
    residuals->push_back(r);
    sum += r * r;
  }
  return pts.empty() ? 0 : std::sqrt(sum / static_cast<double>(pts.size()));
}

}  // namespace

double RobustSigma(std::vector<double> values) {
  if (values.empty()) return 0;
  const double med = Median(values);
  for (double& v : values) v = std::abs(v - med);
  return 1.4826 * Median(values);
}

std::vector<Eigen::Vector2d> FindEdgePoints(const Composite& composite, const Eigen::Vector3d& geom,
                                            double search_px, EdgeMethod method,
                                            const OutlineOptions& options, double* contrast,
                                            int* rays_inside) {
  const int rays =
      std::clamp(static_cast<int>(std::lround(2 * std::numbers::pi * geom.z())), 64, 2880);
  std::vector<RayEdge> edges;
  std::vector<double> angles, steps, f;
  if (rays_inside) *rays_inside = 0;
  for (int k = 0; k < rays; ++k) {
    const double angle = 2 * std::numbers::pi * k / rays;
    // A ray whose profile leaves the image (a sphere cut by the border, a hinted centre just
    // outside it) is read over the widest window about the circle that stays inside, down to
    // kMinWindowPx.
    double w = search_px;
    bool whole = Profile(composite, geom, angle, w, &f);
    while (!whole && w > kMinWindowPx) {
      w = std::max(kMinWindowPx, w - 0.5);
      whole = Profile(composite, geom, angle, w, &f);
    }
    if (!whole) continue;
    if (rays_inside) ++*rays_inside;
    const RayEdge e = method == EdgeMethod::kCrossing ? CrossingEdge(f, w) : AreaEdge(f, w);
    if (!e.found || std::abs(e.contrast) < options.min_contrast) continue;
    edges.push_back(e);
    angles.push_back(angle);
    steps.push_back(std::abs(e.contrast));
  }
  const double typical = Median(steps);
  if (contrast) *contrast = typical;
  std::vector<Eigen::Vector2d> points;
  for (size_t k = 0; k < edges.size(); ++k) {
    if (steps[k] < options.relative_contrast * typical) continue;
    const double r = geom.z() + edges[k].radius;
    points.emplace_back(geom.x() + r * std::cos(angles[k]), geom.y() + r * std::sin(angles[k]));
  }
  return points;
}

Eigen::Vector3d FitCircleAlgebraic(const std::vector<Eigen::Vector2d>& points,
                                   const std::vector<double>& weights) {
  const bool weighted = !weights.empty();
  double total = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = weighted ? weights[i] : 1.0;
    mean += w * points[i], total += w;
  }
  size_t used = 0;
  for (size_t i = 0; i < points.size(); ++i) used += !weighted || weights[i] > 0;
  if (used < 3 || !(total > 0)) throw NumericalError("circle fit: fewer than three outline points");
  mean /= total;
  // x^2 + y^2 + D x + E y + F = 0 in coordinates centred on the points' mean.
  Eigen::MatrixXd a(points.size(), 3);
  Eigen::VectorXd b(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = std::sqrt(weighted ? weights[i] : 1.0);
    const Eigen::Vector2d q = points[i] - mean;
    a.row(static_cast<long>(i)) << w * q.x(), w * q.y(), w;
    b(static_cast<long>(i)) = -w * q.squaredNorm();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 3) throw NumericalError("circle fit: the outline points are collinear");
  const Eigen::Vector3d s = qr.solve(b);
  const Eigen::Vector2d centre(-s(0) / 2, -s(1) / 2);
  const double r2 = centre.squaredNorm() - s(2);
  if (!(r2 > 0)) throw NumericalError("circle fit: no real circle through the outline points");
  return {centre.x() + mean.x(), centre.y() + mean.y(), std::sqrt(r2)};
}

double RimContrastThreshold(const cv::Mat& composite, int depth, double ceiling) {
  std::vector<double> diffs;
  diffs.reserve(composite.total());
  for (int r = 0; r < composite.rows; ++r) {
    const float* p = composite.ptr<float>(r);
    for (int c = 0; c + 1 < composite.cols; ++c) diffs.push_back(std::abs(p[c + 1] - p[c]));
  }
  // Most neighbours differ by noise alone: the median absolute difference is 0.954 deviations
  // of the difference, which is sqrt(2) deviations of a pixel.
  const double sigma = Median(diffs) / (0.954 * std::sqrt(2.0));
  const double quantum = depth == CV_32F ? 0 : 1 / FullScale(depth);
  return std::min(ceiling, std::max({6 * sigma, 1.5 * quantum, 1e-4}));
}

namespace {

// The circle through three points; false when they are (nearly) collinear.
bool CircleThrough(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   Eigen::Vector3d* circle) {
  const Eigen::Vector2d ab = b - a, ac = c - a;
  const double d = 2 * (ab.x() * ac.y() - ab.y() * ac.x());
  if (std::abs(d) < 1e-9 * ab.squaredNorm() * ac.norm()) return false;
  const Eigen::Vector2d o((ac.y() * ab.squaredNorm() - ab.y() * ac.squaredNorm()) / d,
                          (ab.x() * ac.squaredNorm() - ac.x() * ab.squaredNorm()) / d);
  *circle = Eigen::Vector3d(a.x() + o.x(), a.y() + o.y(), o.norm());
  return true;
}

}  // namespace

Eigen::Vector3d LeastMedianCircle(const std::vector<Eigen::Vector2d>& pts,
                                  const Eigen::Vector3d& near, double* median_residual) {
  Eigen::Vector3d best = near;
  std::vector<double> r(pts.size());
  auto median_of = [&](const Eigen::Vector3d& g) {
    for (size_t i = 0; i < pts.size(); ++i) r[i] = std::abs((pts[i] - g.head<2>()).norm() - g.z());
    return Median(r);
  };
  double best_median = median_of(near);
  if (pts.size() < 3) return *median_residual = best_median, best;
  // Triples spread around the circle (a third of it apart, jittered by a fixed sequence), so
  // each is well conditioned; deterministic, so the same images give the same circle.
  const size_t n = pts.size();
  uint64_t state = 0x9e3779b97f4a7c15ull;
  for (int trial = 0; trial < kLeastMedianTrials; ++trial) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const size_t i = static_cast<size_t>(state >> 33) % n;
    const size_t j = (i + n / 3 + static_cast<size_t>(state >> 13) % (n / 6 + 1)) % n;
    const size_t k = (i + 2 * n / 3 + static_cast<size_t>(state >> 43) % (n / 6 + 1)) % n;
    Eigen::Vector3d g;
    if (!CircleThrough(pts[i], pts[j], pts[k], &g)) continue;
    if ((g - near).norm() > 0.25 * near.z()) continue;  // Far from every rim seen so far.
    const double m = median_of(g);
    if (m < best_median) best_median = m, best = g;
  }
  *median_residual = best_median;
  return best;
}

Eigen::Vector3d FitCircleAnchored(const std::vector<Eigen::Vector2d>& pts,
                                  const Eigen::Vector3d& start, double scale,
                                  std::vector<Eigen::Vector2d>* kept) {
  Eigen::Vector3d geom = start;
  std::vector<double> w(pts.size());
  for (int iteration = 0; iteration < 20; ++iteration) {
    for (size_t i = 0; i < pts.size(); ++i) {
      const double u = ((pts[i] - geom.head<2>()).norm() - geom.z()) / scale;
      w[i] = std::abs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0;
    }
    const Eigen::Vector3d next = FitCircleAlgebraic(pts, w);
    const double moved = (next - geom).norm();
    geom = next;
    if (moved < 1e-6) break;
  }
  kept->clear();
  for (size_t i = 0; i < pts.size(); ++i)
    if (std::abs((pts[i] - geom.head<2>()).norm() - geom.z()) < scale) kept->push_back(pts[i]);
  return geom;
}

OutlineFit FitOutline(const std::vector<Composite>& composites, const Eigen::Vector3d& guess,
                      const OutlineOptions& options) {
  // The composite whose rim shows best: most edge points times their median step. The first
  // (the median, free of the highlights and flare that cross the rim in some images) unless
  // another shows clearly more rim (a dark sphere whose background is lit in only some images).
  const Composite* chosen = &composites.front();
  double best = -1;
  for (const Composite& c : composites) {
    double contrast = 0;
    const auto pts =
        FindEdgePoints(c, guess, options.search_px, EdgeMethod::kCrossing, options, &contrast);
    const double score = static_cast<double>(pts.size()) * contrast *
                         (&c == &composites.front() ? kFirstCompositePreference : 1.0);
    if (score > best) best = score, chosen = &c;
  }
  OutlineFit fit;
  fit.geom = guess;
  fit.composite = chosen->name;
  double search = options.search_px;
  std::vector<double> residuals;
  for (int pass = 0; pass < options.passes; ++pass) {
    const EdgeMethod method = pass == 0 ? EdgeMethod::kCrossing : EdgeMethod::kArea;
    std::vector<Eigen::Vector2d> pts =
        FindEdgePoints(*chosen, fit.geom, search, method, options, &fit.contrast, &fit.rays_inside);
    if (pts.size() < 12) {
      throw InputError("sphere near (" + std::to_string(std::lround(guess.x())) + ", " +
                       std::to_string(std::lround(guess.y())) + "): only " +
                       std::to_string(pts.size()) +
                       " outline points found (is it there, and does its rim stand out?)");
    }
    Eigen::Vector3d geom;
    std::vector<Eigen::Vector2d> kept;
    if (pass > 0 || options.anchor_scale_px > 0) {
      // Tukey weights from the last circle. A hint's rough pass weighs its whole trusted band.
      // The fine passes weigh the points within four robust deviations of the last circle
      // (kMinFineScalePx to kMaxFineScalePx): a rim that a minority of rays see displaced (a chrome
      // ball reflects a bright floor to within a pixel of its rim, a stand, a table edge) does not
      // pull it.
      double scale = options.anchor_scale_px;
      Eigen::Vector3d start = fit.geom;
      if (pass > 0) {
        // The circle most rim points agree on (least median of residuals), then Tukey weights
        // within about four of their deviations of it (1.4826 median / 0.6745 for |r|).
        double median = 0;
        start = LeastMedianCircle(pts, fit.geom, &median);
        scale = std::clamp(4 * 1.4826 * median, kMinFineScalePx, kMaxFineScalePx);
      }
      try {
        geom = FitCircleAnchored(pts, start, scale, &kept);
      } catch (const NumericalError&) {
        kept.clear();
      }
      if (kept.size() < 12)
        throw InputError("sphere near (" + std::to_string(std::lround(guess.x())) + ", " +
                         std::to_string(std::lround(guess.y())) + "): only " +
                         std::to_string(kept.size()) + " outline points lie on a circle");
      pts = kept;
    } else {
      geom = FitCircleAlgebraic(pts);
      RmsAbout(pts, geom, &residuals);
      const double limit = std::max(3 * RobustSigma(residuals), 0.3);
      for (size_t i = 0; i < pts.size(); ++i)
        if (std::abs(residuals[i]) <= limit) kept.push_back(pts[i]);
      if (kept.size() >= 12) geom = FitCircleAlgebraic(kept), pts = kept;
    }
    fit.geom = geom;
    fit.edges = pts;
    fit.rms_px = RmsAbout(pts, geom, &residuals);
    search = options.fine_search_px;
  }
  return fit;
}

}  // namespace ptm::lights
