// Light directions for the simulator's light sets (spiral, rings, arc, list), and the turntable
// rotation that takes a camera-frame light into the object frame.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "capture/sim/scene.h"

namespace ptm::sim {

struct LightSet {
  std::vector<Eigen::Vector3d> directions;               // Unit, .lp frame (x right, y up, z out).
  std::vector<std::optional<double>> arc_elevation_deg;  // Set for arc lights only.
};

// Deterministic: the same spec always gives the same directions in the same order.
//   spiral: z = sin(elevation) evenly spaced in [sin(min), sin(max)] (equal area on the band),
//           azimuth advancing by the golden angle from azimuth_offset_deg;
//   rings:  `count` lights evenly in azimuth at each elevation, ring by ring;
//   arc:    elevations evenly from min to max (past 90 the lamp is over on the far side) in the
//           vertical plane at azimuth_deg;
//   list:   as given.
LightSet GenerateLights(const LightSpec& spec);

// Azimuth from +x toward +y, elevation above the surface, both in degrees.
Eigen::Vector3d FromAzimuthElevation(double azimuth_deg, double elevation_deg);

// Rotates `v` about the z axis by `angle_deg`, counter-clockwise in the image (y up). A turntable
// image turned by angle a has light_in_object = RotateAboutZ(light_in_camera, -a).
Eigen::Vector3d RotateAboutZ(const Eigen::Vector3d& v, double angle_deg);

}  // namespace ptm::sim
