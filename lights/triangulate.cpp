#include "lights/triangulate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace ptm::lights {

Triangulation TriangulateLight(const std::vector<Ray>& rays, double min_parallax_deg) {
  Triangulation t;
  if (rays.size() < 2) return t;
  for (size_t a = 0; a < rays.size(); ++a)
    for (size_t b = a + 1; b < rays.size(); ++b) {
      const double c =
          std::clamp(rays[a].direction.normalized().dot(rays[b].direction.normalized()), -1.0, 1.0);
      t.parallax_deg = std::max(t.parallax_deg, std::acos(c) * 180 / std::numbers::pi);
    }
  if (t.parallax_deg < min_parallax_deg) return t;
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Ray& r : rays) {
    const Eigen::Vector3d d = r.direction.normalized();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += p;
    b += p * r.origin;
  }
  t.position = a.ldlt().solve(b);
  double sum = 0;
  bool ahead = true;
  for (const Ray& r : rays) {
    const Eigen::Vector3d d = r.direction.normalized();
    const Eigen::Vector3d v = t.position - r.origin;
    ahead &= v.dot(d) > 0;
    sum += (v - v.dot(d) * d).squaredNorm();
  }
  t.rms = std::sqrt(sum / static_cast<double>(rays.size()));
  t.ok = ahead && t.position.allFinite();
  return t;
}

}  // namespace ptm::lights
