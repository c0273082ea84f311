// Near lights: the point closest, in the least-squares sense, to the rays that leave each
// sphere's highlight along its reflected direction.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace ptm::lights {

struct Ray {
  Eigen::Vector3d origin;     // The highlight's point on its sphere (sphere_model.h units).
  Eigen::Vector3d direction;  // Unit, toward the light.
};

struct Triangulation {
  bool ok = false;  // Two or more rays, enough parallax, the point ahead of every ray.
  Eigen::Vector3d position{0, 0, 0};
  double rms = 0;           // RMS distance of the position from the rays.
  double parallax_deg = 0;  // Largest angle between two rays.
};

// Minimises sum_k |(I - d_k d_k^T)(X - o_k)|^2 (closed form, a 3x3 solve). Not ok when the
// rays differ by less than `min_parallax_deg` (a distant light: no position) or the point
// lies behind a ray's origin.
Triangulation TriangulateLight(const std::vector<Ray>& rays, double min_parallax_deg);

}  // namespace ptm::lights
