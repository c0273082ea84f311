// The lamp of each capture image (docs/simulator.md, `near_lamp` and `flash`): where a lamp at a
// finite distance sits, what a point sees of it, and the flash power of each image.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>

#include "capture/sim/scene.h"

namespace ptm::sim {

// Where image i's lamp sits: distance_px * light, relative to the object-plane centre point C
// (the image centre at height 0), camera frame (x right, y UP, z toward the camera), pixels.
inline Eigen::Vector3d LampPosition(const NearLampSpec& lamp, const Eigen::Vector3d& light) {
  return lamp.distance_px * light.normalized();
}

// The point of the object plane (height 0) under pixel (x, y) (column, row), relative to C, in
// the lamp's frame (y UP).
inline Eigen::Vector3d PlanePoint(const Scene& scene, double x, double y) {
  return {x - (scene.width - 1) / 2.0, (scene.height - 1) / 2.0 - y, 0};
}

// What the point `x` (relative to C) sees of the lamp at `lamp` (relative to C): the unit
// direction toward it and the irradiance falloff (|lamp| / |lamp - x|)^2, 1 at C.
struct LampView {
  Eigen::Vector3d direction;
  double falloff = 1;
};
inline LampView SeeLamp(const Eigen::Vector3d& lamp, const Eigen::Vector3d& x) {
  const Eigen::Vector3d d = lamp - x;
  const double d2 = d.squaredNorm();
  return {d / std::sqrt(d2), lamp.squaredNorm() / d2};
}

// Image i's flash power: 1 without "flash"; else lognormal with mean 1 and relative standard
// deviation power_sigma, from the scene seed and i alone (adding images keeps the earlier ones).
double FlashPower(const Scene& scene, size_t image_index);

}  // namespace ptm::sim
