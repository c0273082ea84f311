#include "capture/sim/spheres.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "capture/sim/render.h"

namespace ptm::sim {
namespace {
constexpr double kDegToRad = std::numbers::pi / 180;

// Length of the overlap of [a0, a1] and [b0, b1] (0 when they are apart).
double Overlap(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

// The stand's rectangle in pixel coordinates (x = column, y = row), edges not pixel centres.
struct StandRect {
  double x0, x1, y0, y1;
};
StandRect StandOf(const SphereSpec& s) {
  const StandSpec& st = *s.stand;
  const double top = s.center_px.y() + st.top_px;
  return {s.center_px.x() - st.width_px / 2, s.center_px.x() + st.width_px / 2, top,
          st.length_px > 0 ? top + st.length_px : std::numeric_limits<double>::infinity()};
}

// Inside a window: r seen through a flat rectangle facing the ball, in the window's own frame
// (right = up_world x forward, up = forward x right), as tangents of its half-angles.
bool InWindow(const WindowSpec& w, const Eigen::Vector3d& r) {
  const Eigen::Vector3d& forward = w.direction;
  const double along = r.dot(forward);
  if (along <= 0) return false;
  // World up is +y; a window straight above or below takes +x as its reference instead.
  Eigen::Vector3d right = Eigen::Vector3d::UnitY().cross(forward);
  if (right.norm() < 1e-9) right = forward.cross(Eigen::Vector3d::UnitX());
  right.normalize();
  const Eigen::Vector3d up = forward.cross(right);
  return std::abs(r.dot(right)) < along * std::tan(w.width_deg * kDegToRad / 2) &&
         std::abs(r.dot(up)) < along * std::tan(w.height_deg * kDegToRad / 2);
}
}  // namespace

Eigen::Vector3d EnvironmentRadiance(const EnvironmentSpec& env, const Eigen::Vector3d& r) {
  for (const WindowSpec& w : env.windows)
    if (InWindow(w, r)) return w.radiance;
  if (env.floor && r.y() < std::sin(env.floor->elevation_deg * kDegToRad)) return env.floor->color;
  // A dim room, brighter toward the ceiling (r.y = 1) than toward the floor.
  return env.room_color * std::max(0.0, 1 + env.room_gradient * r.y());
}

namespace {
// The mirrored view ray r = 2 (n.v) n - v at image point (x, y); false off the sphere.
bool Mirror(const SphereSpec& s, double x, double y, Eigen::Vector3d* r) {
  Eigen::Vector3d n;
  if (!SphereNormal(s, x, y, &n)) return false;
  *r = Eigen::Vector3d(2 * n.z() * n.x(), 2 * n.z() * n.y(), 2 * n.z() * n.z() - 1);
  return true;
}

// The lamp's disc over pixel (col, row) on kLampSamples^2 sub-samples.
LampPart SampleLamp(const SphereSpec& s, int col, int row, const Eigen::Vector3d& light,
                    double cos_lamp) {
  double hits = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
  for (int i = 0; i < kLampSamples; ++i) {
    const double y = row + (i + 0.5) / kLampSamples - 0.5;
    for (int j = 0; j < kLampSamples; ++j) {
      const double x = col + (j + 0.5) / kLampSamples - 0.5;
      Eigen::Vector3d r;
      if (!Mirror(s, x, y, &r) || r.dot(light) <= cos_lamp) continue;
      hits += 1, sx += x, sy += y, sxx += x * x, syy += y * y;
    }
  }
  LampPart part;
  if (hits == 0) return part;
  part.value = static_cast<float>(s.lamp_radiance * hits / (kLampSamples * kLampSamples));
  part.x = sx / hits, part.y = sy / hits;
  part.var_x = std::max(0.0, sxx / hits - part.x * part.x);
  part.var_y = std::max(0.0, syy / hits - part.y * part.y);
  return part;
}
}  // namespace

float ChromePixel(const SphereSpec& s, const EnvironmentSpec* env, int col, int row,
                  const Eigen::Vector3d& light_in_camera, Eigen::Vector3f* colour, LampPart* lamp) {
  const double lamp_rad = s.lamp_radius_deg * kDegToRad, cos_lamp = std::cos(lamp_rad);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int inside = 0;
  double nearest = -2;  // The sub-samples' largest r . l (the lamp's nearest approach).
  Eigen::Vector3d first, last;
  for (int i = 0; i < kSphereSamples; ++i) {
    for (int j = 0; j < kSphereSamples; ++j) {
      Eigen::Vector3d r;
      const double x = col + (j + 0.5) / kSphereSamples - 0.5,
                   y = row + (i + 0.5) / kSphereSamples - 0.5;
      if (!Mirror(s, x, y, &r)) continue;
      if (env) sum += s.reflectance * EnvironmentRadiance(*env, r);
      // The lamp is a small disc about its direction: r = l where n = h, today's highlight.
      if (!lamp) {
        if (r.dot(light_in_camera) > cos_lamp) sum.array() += s.lamp_radiance;
      } else {
        nearest = std::max(nearest, r.dot(light_in_camera));
        if (inside == 0) first = r;
        last = r;
      }
      ++inside;
    }
  }
  if (inside > 0) *colour = (sum / inside).cast<float>();
  if (lamp) {
    *lamp = LampPart{};
    // The disc may touch the pixel where the sub-samples come within its radius plus the
    // angle the mirrored ray turns across the pixel (the sub-samples' diagonal, and a half).
    // A pixel the rim crosses is always sampled finely.
    const double span = inside == kSphereSamples * kSphereSamples
                            ? 1.5 * std::acos(std::clamp(first.dot(last), -1.0, 1.0))
                            : std::numbers::pi;
    if (inside > 0 && std::acos(std::clamp(nearest, -1.0, 1.0)) < lamp_rad + span)
      *lamp = SampleLamp(s, col, row, light_in_camera, cos_lamp);
  }
  return static_cast<float>(inside) / (kSphereSamples * kSphereSamples);
}

void DrawBackdrops(const std::vector<SphereSpec>& spheres, cv::Mat* image, int pad) {
  const int last_row = image->rows - 1 - pad, last_col = image->cols - 1 - pad;
  for (const SphereSpec& s : spheres) {
    if (!s.backdrop) continue;
    const BackdropSpec& b = *s.backdrop;
    const int r0 = std::max(-pad, static_cast<int>(std::floor(s.center_px.y() - b.radius_px - 1)));
    const int r1 =
        std::min(last_row, static_cast<int>(std::ceil(s.center_px.y() + b.radius_px + 1)));
    const int c0 = std::max(-pad, static_cast<int>(std::floor(s.center_px.x() - b.radius_px - 1)));
    const int c1 =
        std::min(last_col, static_cast<int>(std::ceil(s.center_px.x() + b.radius_px + 1)));
    for (int r = r0; r <= r1; ++r) {
      // The table edge: a one-pixel ramp from the backdrop to the table across table_y_px.
      const double below = b.table_y_px ? std::clamp(r - *b.table_y_px + 0.5, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d colour = b.color + (b.table_color - b.color) * below;
      const cv::Vec3f paint(colour.x(), colour.y(), colour.z());
      cv::Vec3f* out = image->ptr<cv::Vec3f>(r + pad) + pad;
      for (int c = c0; c <= c1; ++c) {
        // Coverage ramps over one pixel across the disc's edge, like the albedo regions.
        const double d = std::hypot(c - s.center_px.x(), r - s.center_px.y());
        const float cover = static_cast<float>(std::clamp(b.radius_px + 0.5 - d, 0.0, 1.0));
        Cover(paint, cover, &out[c]);
      }
    }
  }
}

void DrawStand(const SphereSpec& s, cv::Mat* image, int pad) {
  const StandRect rect = StandOf(s);
  const cv::Vec3f paint(s.stand->color.x(), s.stand->color.y(), s.stand->color.z());
  const int r0 = std::max(-pad, static_cast<int>(std::floor(rect.y0)));
  const int r1 = static_cast<int>(std::min<double>(image->rows - 1 - pad, std::ceil(rect.y1)));
  const int c0 = std::max(-pad, static_cast<int>(std::floor(rect.x0)));
  const int c1 = std::min(image->cols - 1 - pad, static_cast<int>(std::ceil(rect.x1)));
  for (int r = r0; r <= r1; ++r) {
    const double fy = Overlap(r - 0.5, r + 0.5, rect.y0, rect.y1);
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r + pad) + pad;
    for (int c = c0; c <= c1; ++c) {
      // The fraction of the pixel's square the post covers: exact for an axis-aligned box.
      const float cover = static_cast<float>(fy * Overlap(c - 0.5, c + 0.5, rect.x0, rect.x1));
      Cover(paint, cover, &out[c]);
    }
  }
}

bool BackdropOrStandTouches(const SphereSpec& s, int col, int row) {
  if (s.backdrop &&
      std::hypot(col - s.center_px.x(), row - s.center_px.y()) < s.backdrop->radius_px + 0.75)
    return true;
  if (!s.stand) return false;
  const StandRect rect = StandOf(s);
  return Overlap(row - 0.5, row + 0.5, rect.y0, rect.y1) > 0 &&
         Overlap(col - 0.5, col + 0.5, rect.x0, rect.x1) > 0;
}

}  // namespace ptm::sim
