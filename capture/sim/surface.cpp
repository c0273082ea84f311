#include "capture/sim/surface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "capture/sim/random.h"

namespace ptm::sim {
namespace {
// Gaussians are negligible past this many sigmas (exp(-18) ~ 1.5e-8 of the peak).
constexpr double kCutoffSigmas = 6;
constexpr uint64_t kTextureStream = 0x74657874ull;  // "text"
constexpr uint64_t kAlbedoStream = 0x616C6264ull;   // "albd"
constexpr double kDegToRad = std::numbers::pi / 180;

// Height and its gradient with respect to column and row (rows grow downward).
struct HeightSample {
  double h = 0, d_col = 0, d_row = 0;
  void AddGaussian(double peak, double sigma, double dc, double dr) {  // (dc, dr) = p - nearest.
    double d2 = dc * dc + dr * dr, s2 = sigma * sigma;
    if (d2 > kCutoffSigmas * kCutoffSigmas * s2) return;
    double g = peak * std::exp(-0.5 * d2 / s2);
    h += g;
    d_col -= g * dc / s2;
    d_row -= g * dr / s2;
  }
  // h = height sin(k (p . d) + phase), k = 2 pi / period, d at angle_deg (y up); (x, y_up) is
  // the offset from the image centre.
  void AddGrating(const Feature& f, double x, double y_up) {
    const double k = 2 * std::numbers::pi / f.period_px, a = f.angle_deg * kDegToRad;
    const double dx = std::cos(a), dy = std::sin(a);
    const double arg = k * (x * dx + y_up * dy) + f.phase_deg * kDegToRad;
    const double slope = f.height_px * k * std::cos(arg);  // Along d.
    h += f.height_px * std::sin(arg);
    d_col += slope * dx;
    d_row -= slope * dy;  // Rows grow downward, against y_up.
  }
};

// (p - nearest point of the polyline), the offset to the closest segment.
Eigen::Vector2d OffsetToPolyline(const std::vector<Eigen::Vector2d>& points,
                                 const Eigen::Vector2d& p) {
  Eigen::Vector2d best(1e30, 1e30);
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    Eigen::Vector2d a = points[i], ab = points[i + 1] - points[i];
    double len2 = ab.squaredNorm();
    double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    Eigen::Vector2d off = p - (a + t * ab);
    if (off.squaredNorm() < best.squaredNorm()) best = off;
  }
  return best;
}

// A feature with the box outside which it contributes nothing (6 sigma around its support).
struct PlacedFeature {
  const Feature* feature;
  Eigen::Vector2d lo, hi;
};

// The scene's surface and albedo with everything that does not depend on the pixel prepared
// once: feature boxes, noise seeds.
class SurfaceEvaluator {
 public:
  explicit SurfaceEvaluator(const Scene& scene)
      : scene_(scene),
        texture_(scene.surface.texture ? scene.surface.texture->scale_px : 1,
                 scene.surface.texture ? scene.surface.texture->octaves : 1,
                 Hash(scene.seed, kTextureStream)) {
    for (const Feature& f : scene.surface.features) {
      const bool everywhere = f.type == Feature::Type::kPlane || f.type == Feature::Type::kGrating;
      const double reach = everywhere ? 1e300 : kCutoffSigmas * f.sigma_px;
      Eigen::Vector2d lo = f.center_px, hi = f.center_px;
      if (!f.points_px.empty()) lo = hi = f.points_px[0];
      for (const Eigen::Vector2d& q : f.points_px) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
      features_.push_back({&f, lo.array() - reach, hi.array() + reach});
    }
    const uint64_t albedo_seed = Hash(scene.seed, kAlbedoStream);
    const NoiseSpec noise = scene.albedo.noise.value_or(NoiseSpec{});
    for (int k = 0; k < 3; ++k)
      albedo_noise_.emplace_back(noise.scale_px, noise.octaves, Hash(albedo_seed, k));
  }

  HeightSample Height(double col, double row) const;
  Eigen::Vector3d Albedo(double col, double row) const;

 private:
  const Scene& scene_;
  std::vector<PlacedFeature> features_;
  FractalNoise texture_;
  std::vector<FractalNoise> albedo_noise_;
};

HeightSample SurfaceEvaluator::Height(double col, double row) const {
  HeightSample s;
  const Eigen::Vector2d p(col, row);
  const double cx = (scene_.width - 1) / 2.0, cy = (scene_.height - 1) / 2.0;
  for (const PlacedFeature& placed : features_) {
    if ((p.array() < placed.lo.array()).any() || (p.array() > placed.hi.array()).any()) continue;
    const Feature& f = *placed.feature;
    switch (f.type) {
      case Feature::Type::kPlane:  // slope is (dh/dx, dh/dy) with y up: dh/drow = -slope.y.
        s.h += f.slope.x() * (col - cx) - f.slope.y() * (row - cy);
        s.d_col += f.slope.x();
        s.d_row -= f.slope.y();
        break;
      case Feature::Type::kBump: {
        Eigen::Vector2d off = p - f.center_px;
        s.AddGaussian(f.height_px, f.sigma_px, off.x(), off.y());
        break;
      }
      case Feature::Type::kRidge: {
        Eigen::Vector2d off = OffsetToPolyline(f.points_px, p);
        s.AddGaussian(f.height_px, f.sigma_px, off.x(), off.y());
        break;
      }
      case Feature::Type::kGrating:
        s.AddGrating(f, col - cx, cy - row);
        break;
    }
  }
  if (const auto& t = scene_.surface.texture) {
    NoiseSample n = texture_(col, row);
    s.h += t->amplitude * n.value;
    s.d_col += t->amplitude * n.dx;
    s.d_row += t->amplitude * n.dy;
  }
  const double k = scene_.surface.height_scale;
  s.h *= k, s.d_col *= k, s.d_row *= k;
  return s;
}

// Signed distance to a region's edge (negative inside); rectangles (and a checker's bounds)
// cover pixel centres from min_px to max_px inclusive, so their edges sit half a pixel outside
// those centres. An unbounded checker is inside everywhere.
double SignedDistance(const Region& r, const Eigen::Vector2d& p) {
  if (r.shape == Region::Shape::kDisc) return (p - r.center_px).norm() - r.radius_px;
  if (r.shape == Region::Shape::kChecker && !r.bounded) return -1e30;
  Eigen::Vector2d centre = (r.min_px + r.max_px) / 2;
  Eigen::Vector2d half = (r.max_px - r.min_px) / 2 + Eigen::Vector2d(0.5, 0.5);
  Eigen::Vector2d q = (p - centre).cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0);
}

// A square wave of period 2 cell along u: +1 on [0, cell), -1 on [cell, 2 cell), ramping
// linearly through 0 over the pixel about each edge (the regions' 1-px soft edge).
double CheckerWave(double u, double cell) {
  const double m = u - 2 * cell * std::floor(u / (2 * cell));  // In [0, 2 cell).
  const double d = m < cell ? std::min(m, cell - m) : std::min(m - cell, 2 * cell - m);
  return (m < cell ? 1 : -1) * std::min(1.0, 2 * d);
}

// A region's colour at p: its colour, or for a checker the cell's. The checker's grid starts at
// the top-left edge of its bounds (of the image when unbounded), turned about it by angle_deg
// counter-clockwise; (u, v) run along its rows and columns (v down the image at angle 0). The
// product of the two waves blends the colours bilinearly where edges cross.
Eigen::Vector3d RegionColor(const Region& r, const Eigen::Vector2d& p) {
  if (r.shape != Region::Shape::kChecker) return r.color;
  const Eigen::Vector2d origin =
      (r.bounded ? r.min_px : Eigen::Vector2d::Zero()) - Eigen::Vector2d(0.5, 0.5);
  const double a = r.angle_deg * kDegToRad, ca = std::cos(a), sa = std::sin(a);
  const double x = p.x() - origin.x(), y_up = origin.y() - p.y();
  const double u = ca * x + sa * y_up, v = -(-sa * x + ca * y_up);  // R(-angle), v back down.
  const double w = CheckerWave(u, r.cell_px) * CheckerWave(v, r.cell_px);
  if (w >= 1) return r.color;
  if (w <= -1) return r.color2;
  return r.color + (r.color2 - r.color) * ((1 - w) / 2);
}

Eigen::Vector3d SurfaceEvaluator::Albedo(double col, double row) const {
  const AlbedoSpec& a = scene_.albedo;
  Eigen::Vector3d c = a.color;
  for (const Region& r : a.regions) {
    double cover = std::clamp(0.5 - SignedDistance(r, {col, row}), 0.0, 1.0);  // 1-px soft edge.
    if (cover > 0) c += cover * (RegionColor(r, {col, row}) - c);
  }
  if (a.noise) {
    for (int k = 0; k < 3; ++k) c[k] += a.noise->amplitude * albedo_noise_[k](col, row).value;
    c = c.cwiseMax(0.0).cwiseMin(1.0);
  }
  return c;
}
}  // namespace

ObjectMaps BuildObjectMaps(const Scene& scene) {
  ObjectMaps maps;
  maps.height.create(scene.height, scene.width, CV_32F);
  maps.normal.create(scene.height, scene.width, CV_32FC3);
  maps.albedo.create(scene.height, scene.width, CV_32FC3);
  const SurfaceEvaluator surface(scene);
  cv::parallel_for_(cv::Range(0, scene.height), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      float* h = maps.height.ptr<float>(r);
      cv::Vec3f* n = maps.normal.ptr<cv::Vec3f>(r);
      cv::Vec3f* a = maps.albedo.ptr<cv::Vec3f>(r);
      for (int c = 0; c < scene.width; ++c) {
        HeightSample s = surface.Height(c, r);
        h[c] = static_cast<float>(s.h);
        // Up the image is -row, so dh/dy = -dh/drow and n ~ (-dh/dx, -dh/dy, 1) = (-d_col, d_row,
        // 1).
        Eigen::Vector3d normal = Eigen::Vector3d(-s.d_col, s.d_row, 1).normalized();
        n[c] = cv::Vec3f(normal.x(), normal.y(), normal.z());
        Eigen::Vector3d colour = surface.Albedo(c, r);
        a[c] = cv::Vec3f(colour.x(), colour.y(), colour.z());
      }
    }
  });
  cv::transpose(maps.height, maps.height_t);
  return maps;
}

}  // namespace ptm::sim
