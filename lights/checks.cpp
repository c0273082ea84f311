#include "lights/checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "lights/refine.h"

namespace ptm::lights {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;
// The refined highlight may sit this far outside the blob's quarter-peak radius: the centroid
// and the model's reflection point are both sub-pixel estimates.
constexpr double kBlobSlackPx = 1.0;
// The refined highlight's move from the blob may turn the light this far: what the closed form
// legitimately misses (up to 5 degrees on a perspective sphere, docs/lights.md). On a small
// sphere the pixel bound above allows more (one pixel turns a light on a 15 px ball by 8 deg).
constexpr double kMaxRefineTurnDeg = 5.0;
// A highlight whose quarter-peak part is at most this many pixels places the light only to
// within half a pixel (its centroid is a pixel's centre or the middle of two).
constexpr double kUnresolvedAreaPx = 2.0;
// A refined light whose standard deviation (covariance) exceeds this is not determined by its
// pixels: the promise is no ok light 5 degrees off.
constexpr double kMaxUncertaintyDeg = 5.0;
// The light error half a pixel may cause before an unresolved highlight's light is not ok.
constexpr double kMaxQuantisationDeg = 5.0;

// How far half a pixel turns the light at a highlight `rho` px from the centre of a sphere of
// radius r, radially (the steepest way): the normal tilts by 0.5 / (r cos theta), the light by
// twice that.
double HalfPixelTurnDeg(double rho, double r) {
  const double cos_theta = std::sqrt(std::max(1e-6, 1 - std::pow(std::min(rho / r, 1.0), 2)));
  return 2 * 0.5 / (r * cos_theta) * kDeg;
}

// The point where `p` enters the crop's pixels (p itself when inside).
Eigen::Vector2d IntoCrop(const Eigen::Vector2d& p, const cv::Rect& crop) {
  return {std::clamp(p.x(), crop.x - 0.5, crop.x + crop.width - 0.5),
          std::clamp(p.y(), crop.y - 0.5, crop.y + crop.height - 0.5)};
}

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

// The most that a circle trust_px off the fitted one (in cx, cy and r together) turns the light
// reflected at the same pixel, degrees: trust_px times the largest singular value of the
// light's derivative by the circle.
double HintTiltDeg(const CameraModel& camera, const SphereFit& fit, const SphereLight& l) {
  const Eigen::Vector2d px = HighlightPixel(camera, fit.geom, l.direction);
  constexpr double kStep = 0.05;
  Eigen::Matrix3d jacobian;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d up = fit.geom, down = fit.geom;
    up[k] += kStep, down[k] -= kStep;
    jacobian.col(k) =
        (MirrorDirection(camera, up, px) - MirrorDirection(camera, down, px)) / (2 * kStep);
  }
  const double gain = Eigen::JacobiSVD<Eigen::Matrix3d>(jacobian).singularValues()[0];
  return fit.trust_px * gain * kDeg;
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

double HintSigmaPx(double trust_px) { return trust_px / std::sqrt(3.0); }

void CheckSphere(const SphereWork& work, const CameraModel& camera, const LightsOptions& options,
                 bool refined, SphereFit* fit, std::vector<SphereLight>* lights) {
  if (fit->composite != "hint" && fit->edge_rms_px > MaxOutlineRmsPx(fit->geom.z())) {
    fit->suspect = true;
    fit->reason = Format(
        "its outline fits a circle poorly (rms %.2f px, more than %.2f): not a sphere's rim, or "
        "not only the rim",
        fit->edge_rms_px, MaxOutlineRmsPx(fit->geom.z()));
  }
  // A rim shows all round where the sphere is in the image, less what a stand, a table edge or
  // a reflected edge hides (the chrome samples keep 57-100% of their rays, 39% through blur
  // and JPEG on the faintest); an outline on far fewer rays is an arc of something else, such as
  // an edge inside the sphere (a detected circle on a JPEG chrome ball: 10%, lights 21-38 deg
  // off and ok).
  if (!fit->suspect && fit->composite != "hint" && fit->edge_rays > 0 &&
      fit->edge_points < kMinRimShare * fit->edge_rays) {
    fit->suspect = true;
    fit->reason = Format(
        "its rim shows on only %.0f%% of its outline in the image (at least %.0f%%): an arc of "
        "something else, not the sphere's outline",
        100.0 * fit->edge_points / fit->edge_rays, 100 * kMinRimShare);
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
    const double rho = (l.centroid_px - fit->geom.head<2>()).norm();
    if (rho > fit->geom.z())
      MarkSuspect(&l, Format("the highlight (%.1f, %.1f) lies outside the sphere's disc",
                             l.centroid_px.x(), l.centroid_px.y()));
    const Blob& blob = work.obs[i].best;
    const double quantisation_deg = HalfPixelTurnDeg(rho, fit->geom.z());
    // Unresolved: one or two pixels, or under a lens's blur (the rim's, sigma b) no larger
    // than the blur makes a point: its quarter-peak disc, radius b sqrt(2 ln 4). A cut one's
    // centre is not known (a 15 px chrome ball's lamp through a 1 px blur, cut by the border,
    // was refined 10.4 deg off, ok).
    const double point_radius = fit->blur_px * std::sqrt(2 * std::log(4.0));
    const bool unresolved =
        blob.radius_px * blob.radius_px * std::numbers::pi <=
        kUnresolvedAreaPx + point_radius * point_radius * std::numbers::pi + 1e-9;
    if (unresolved && blob.cut)
      MarkSuspect(&l, Format("the highlight at (%.1f, %.1f) is one or two pixels cut by the image "
                             "border: where its centre lies is not known",
                             l.centroid_px.x(), l.centroid_px.y()));
    if (unresolved && quantisation_deg > kMaxQuantisationDeg)
      MarkSuspect(&l, Format("the highlight is one or two pixels on a sphere this small: half a "
                             "pixel turns its light by %.1f deg (at most %.1f)",
                             quantisation_deg, kMaxQuantisationDeg));
    // Part of the highlight lies under a region saturated in every image (a window's
    // reflection): neither its centroid nor a lobe fitted to its visible part says where its
    // centre is (the refinement put one 5 degrees off, ok, on a chrome ball).
    if (blob.hidden)
      MarkSuspect(&l, Format("the highlight at (%.1f, %.1f) runs into a region saturated in "
                             "every image (a window's reflection): part of it is hidden, and "
                             "where its centre lies is not known",
                             l.centroid_px.x(), l.centroid_px.y()));
    // A hint that stands is the user's word, its tolerance in the light's deviation (t / sqrt 3
    // on each of cx, cy and r). A light is refused when a circle t off the hint (in cx, cy and r
    // together: the RMS offset of the trust region's circles) can turn it by more than 5 deg.
    // The region's corners (sqrt 3 t) are no test: they refused 7 of 12 right lights of an
    // exact hint on a dark chrome ball (5.0-6.1 deg there, 0.15 deg mean error); the deviation
    // alone (at most 5 deg) let a rough hint 6.7 px off, its tolerance 5 px, give 9 ok lights
    // 6.5 deg off (4 stated).
    const double hint_tilt = fit->hint_stands ? HintTiltDeg(camera, *fit, l) : 0;
    if (hint_tilt > kMaxUnverifiedTiltDeg)
      MarkSuspect(&l, Format("the rim does not confirm the hint, and a circle %.1f px off it (its "
                             "tolerance) turns this light by up to %.1f deg (at most %.1f): give "
                             "the circle more precisely (--sphere, --hint-tolerance)",
                             fit->trust_px, hint_tilt, kMaxUnverifiedTiltDeg));
    if (!refined) {
      if (blob.cut)
        MarkSuspect(&l, Format("the highlight at (%.1f, %.1f) is cut by the image border: its "
                               "centroid is not its centre (the refinement fits its visible "
                               "part; it is off with --no-refine)",
                               l.centroid_px.x(), l.centroid_px.y()));
      continue;
    }
    if (l.refined && !(l.uncertainty_deg <= kMaxUncertaintyDeg))
      MarkSuspect(&l, Format("its highlight's pixels hardly determine the light (one standard "
                             "deviation %.1f deg, at most %.1f)",
                             l.uncertainty_deg, kMaxUncertaintyDeg));
    // A cut highlight's centre may lie beyond the border: the move is measured to where the
    // refined highlight enters the image, and the closed form is no reference for its angle.
    const Eigen::Vector2d seen = blob.cut ? IntoCrop(l.highlight_px, work.crop) : l.highlight_px;
    const double moved = (seen - l.centroid_px).norm();
    const double bound = blob.radius_px + kBlobSlackPx;
    const double angle = AngleDeg(l.direction, l.direction_closed);
    // The turn the move alone makes, on the refined sphere (the perspective outline alone can
    // turn a light by a few degrees from the closed form's circle).
    const double move_turn =
        AngleDeg(l.direction, MirrorDirection(camera, fit->geom, l.centroid_px));
    if (moved > bound)
      MarkSuspect(&l, Format("the refinement moved the highlight %.1f px from the blob it was "
                             "fitted to (at most %.1f px), %.1f deg from the closed form",
                             moved, bound, angle));
    else if (!blob.cut && move_turn > kMaxRefineTurnDeg)
      MarkSuspect(&l, Format("the refinement's %.1f px move from the blob turned the light %.1f "
                             "deg (at most %.1f deg) on a sphere this small",
                             moved, move_turn, kMaxRefineTurnDeg));
  }
}

}  // namespace ptm::lights
