// Self-checks of every estimate the lights stage makes, so that no wrong light leaves it with
// status `ok` (docs/lights.md, "Checks"). Each check is physical or compares two estimates:
//
//   * the sphere's outline must fit a circle about as well as a real rim does, and show on at
//     least a quarter of its rays in the image (else it is an arc of something else);
//   * a hinted sphere (and a detected one, about its outline) is refined only inside a trust
//     region; a solution that wants to leave it stops at the edge (and says so); when the rim
//     in the images lies so far beyond a hint's region that the lights could tilt by more than
//     kMaxRefusedTiltDeg, the hint and the images disagree and the sphere is suspect;
//   * a light must point into the camera's hemisphere (z > 0): a lamp behind the object lights
//     nothing the camera sees, and such a "light" is the sign of a wrong sphere (unless the
//     capture is back-lit on purpose: LightsOptions::allow_behind);
//   * the refined light must reflect at a point inside the blob that the closed form measured
//     (the refinement corrects the centroid's bias, which is smaller than the blob), and that
//     move must not turn the light by more than the closed form can be off; a highlight cut by
//     the image border is measured where it enters the image, and is not ok unrefined;
//   * a highlight of one or two pixels is not ok where half a pixel turns its light by more
//     than 5 degrees (a small sphere, near its rim), nor when the border cuts it;
//   * the highlight must lie inside the sphere's disc.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "lights/lights.h"
#include "lights/work.h"

namespace ptm::lights {

// The angle between two directions (need not be unit), degrees.
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// The trust region of a sphere started at radius r: max(tolerance_px, fraction * r) pixels on
// each of cx, cy and r.
double TrustRadius(double radius_px, const LightsOptions& options);

// Holds `geom` inside the box of half-width `trust_px` about `start` (each of cx, cy, r).
// Returns the size of the move that was refused (0 when `geom` was inside).
double ClampToTrust(const Eigen::Vector3d& start, double trust_px, Eigen::Vector3d* geom);

// Inside a trust region of half-width t (a box on cx, cy, r) the rim can move by up to
// (1 + sqrt(2)) t.
inline constexpr double kRimReachPerTrust = 2.4142135623730951;

// Least share of an outline's bins inside the image that show the rim: on fewer it is an arc
// of something else (a detected sphere is then suspect), or cannot confirm a hint (which then
// stands as given).
inline constexpr double kMinRimShare = 0.25;

// A hint the rim does not confirm stands as given; its tolerance t, read as the bound of a
// uniform error on each of cx, cy and r, is a standard deviation of t / sqrt(3) on each.
double HintSigmaPx(double trust_px);

// A standing hint's light is ok only when no circle its tolerance off (in cx, cy and r
// together) turns it by more than this.
inline constexpr double kMaxUnverifiedTiltDeg = 5.0;

// A rim that lies m px beyond a hint's trust region tilts the normals by up to m / r radians
// and the lights by twice that: past this many degrees the hint's lights are not trusted.
inline constexpr double kMaxRefusedTiltDeg = 1.0;

// The outline's RMS above which a sphere is suspect: a real rim fits a circle to a few
// hundredths of a pixel; max(0.5 px, 1% of the radius) allows noise and a soft edge, and an
// outline that far off tilts lights by about a degree (2 rms / r radians).
double MaxOutlineRmsPx(double radius_px);

// Runs the checks on one sphere's fit and its lights (after the refinement), turning a failed
// light's status into kSuspect with the reason. `work` holds the closed-form blobs.
void CheckSphere(const SphereWork& work, const CameraModel& camera, const LightsOptions& options,
                 bool refined, SphereFit* fit, std::vector<SphereLight>* lights);

}  // namespace ptm::lights
