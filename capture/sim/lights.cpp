#include "capture/sim/lights.h"

#include <cmath>
#include <numbers>

namespace ptm::sim {
namespace {
constexpr double kDeg = std::numbers::pi / 180;
// 360 (1 - 1/phi): successive spiral lights never line up in azimuth.
constexpr double kGoldenAngleDeg = 137.50776405003785;

void Spiral(const LightSpec& spec, LightSet* set) {
  const double z0 = std::sin(spec.min_elevation_deg * kDeg);
  const double z1 = std::sin(spec.max_elevation_deg * kDeg);
  for (int i = 0; i < spec.count; ++i) {
    double z = z0 + (z1 - z0) * (i + 0.5) / spec.count;
    double elevation = std::asin(std::min(1.0, z)) / kDeg;
    set->directions.push_back(
        FromAzimuthElevation(spec.azimuth_offset_deg + i * kGoldenAngleDeg, elevation));
  }
}

void Arc(const LightSpec& spec, LightSet* set) {
  for (int i = 0; i < spec.count; ++i) {
    double t = spec.count == 1 ? 0.5 : static_cast<double>(i) / (spec.count - 1);
    double elevation =
        spec.min_elevation_deg + (spec.max_elevation_deg - spec.min_elevation_deg) * t;
    set->directions.push_back(FromAzimuthElevation(spec.azimuth_deg, elevation));
    set->arc_elevation_deg.resize(set->directions.size() - 1);
    set->arc_elevation_deg.push_back(elevation);
  }
}
}  // namespace

Eigen::Vector3d FromAzimuthElevation(double azimuth_deg, double elevation_deg) {
  double a = azimuth_deg * kDeg, e = elevation_deg * kDeg;
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e))
      .normalized();
}

Eigen::Vector3d RotateAboutZ(const Eigen::Vector3d& v, double angle_deg) {
  double c = std::cos(angle_deg * kDeg), s = std::sin(angle_deg * kDeg);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

LightSet GenerateLights(const LightSpec& spec) {
  LightSet set;
  switch (spec.type) {
    case LightSpec::Type::kSpiral:
      Spiral(spec, &set);
      break;
    case LightSpec::Type::kRings:
      for (const Ring& ring : spec.rings)
        for (int k = 0; k < ring.count; ++k)
          set.directions.push_back(FromAzimuthElevation(
              ring.azimuth_offset_deg + 360.0 * k / ring.count, ring.elevation_deg));
      break;
    case LightSpec::Type::kArc:
      Arc(spec, &set);
      break;
    case LightSpec::Type::kList:
      set.directions = spec.directions;
      break;
  }
  set.arc_elevation_deg.resize(set.directions.size());
  return set;
}

}  // namespace ptm::sim
