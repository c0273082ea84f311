#include "lights/checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace ptm::lights {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;
// The refined highlight may sit this far outside the blob's quarter-peak radius: the centroid
// and the model's reflection point are both sub-pixel estimates.
constexpr double kBlobSlackPx = 1.0;

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  return buffer;
}

// An ok light that fails a check becomes suspect; one already flagged (shadowed, ambiguous)
// keeps its status, which says more, and gets the reason. The first failed check is the reason.
void MarkSuspect(SphereLight* l, const std::string& reason) {
  if (!l->reason.empty()) return;
  if (l->status == LightStatus::kOk) l->status = LightStatus::kSuspect;
  l->reason = reason;
}

}  // namespace

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.normalized().cross(b.normalized()).norm(),
                    a.normalized().dot(b.normalized())) *
         kDeg;
}

double TrustRadius(double radius_px, const LightsOptions& o) {
  return std::max(o.hint_tolerance_px, o.hint_tolerance_fraction * radius_px);
}

double ClampToTrust(const Eigen::Vector3d& start, double trust_px, Eigen::Vector3d* geom) {
  double refused = 0;
  for (int k = 0; k < 3; ++k) {
    const double lo = start[k] - trust_px, hi = start[k] + trust_px;
    const double held = std::clamp((*geom)[k], lo, hi);
    refused = std::max(refused, std::abs((*geom)[k] - held));
    (*geom)[k] = held;
  }
  return refused;
}

double MaxOutlineRmsPx(double radius_px) { return std::max(0.5, 0.01 * radius_px); }

void CheckSphere(const SphereWork& work, const LightsOptions& options, bool refined,
                 SphereFit* fit, std::vector<SphereLight>* lights) {
  if (fit->composite != "hint" && fit->edge_rms_px > MaxOutlineRmsPx(fit->geom.z())) {
    fit->suspect = true;
    fit->reason = Format(
        "its outline fits a circle poorly (rms %.2f px, more than %.2f): not a sphere's rim, or "
        "not only the rim",
        fit->edge_rms_px, MaxOutlineRmsPx(fit->geom.z()));
  }
  const double unverified_tilt_deg = 2 * kRimReachPerTrust * fit->trust_px / fit->geom.z() * kDeg;
  if (fit->composite == "hint" && unverified_tilt_deg > kMaxUnverifiedTiltDeg) {
    fit->suspect = true;
    fit->reason = Format(
        "no rim near the hint to check it by, and a hint this rough (%.1f px) could tilt lights "
        "by up to %.1f deg: give the circle more precisely (--sphere, --hint-tolerance)",
        fit->trust_px, unverified_tilt_deg);
  }
  const double refused_tilt_deg = 2 * work.refused_px / fit->geom.z() * kDeg;
  if (!fit->suspect && refused_tilt_deg > kMaxRefusedTiltDeg) {
    fit->suspect = true;
    fit->reason = Format(
        "the rim in the images lies %.1f px beyond the hint's trust region (lights could tilt "
        "by %.1f deg): give a better hint or a larger --hint-tolerance",
        work.refused_px, refused_tilt_deg);
  }
  for (size_t i = 0; i < lights->size(); ++i) {
    SphereLight& l = (*lights)[i];
    if (!l.has_direction || l.by_hand) continue;
    if (fit->suspect) MarkSuspect(&l, "its sphere failed a check: " + fit->reason);
    if (!options.allow_behind && !(l.direction.z() > 0))
      MarkSuspect(&l, Format("the light points away from the camera (z = %.2f): the sphere or "
                             "its highlight is wrong (--allow-behind for back lighting)",
                             l.direction.z()));
    const Eigen::Vector2d centre = fit->geom.head<2>();
    if ((l.centroid_px - centre).norm() > fit->geom.z())
      MarkSuspect(&l, Format("the highlight (%.1f, %.1f) lies outside the sphere's disc",
                             l.centroid_px.x(), l.centroid_px.y()));
    if (refined) {
      const double blob_radius = work.obs[i].best.radius_px;
      const double moved = (l.highlight_px - l.centroid_px).norm();
      const double bound = blob_radius + kBlobSlackPx;
      if (moved > bound) {
        const double angle = AngleDeg(l.direction, l.direction_closed);
        MarkSuspect(&l, Format("the refinement moved the highlight %.1f px from the blob it was "
                               "fitted to (at most %.1f px), %.1f deg from the closed form",
                               moved, bound, angle));
      }
    }
  }
}

}  // namespace ptm::lights
