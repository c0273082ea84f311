// The reference spheres' optional looks (docs/simulator.md, `spheres`): chrome balls reflecting
// the `environment`, dark backdrops (with a table edge) painted behind them and stands in front
// of their lower rim. The glossy ball itself is drawn in render.cpp, which calls these.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "capture/sim/scene.h"

namespace ptm::sim {

// Sub-samples per pixel side for spheres: the highlight of a sharp lobe is only a pixel or two
// wide, so it is averaged over the pixel (4 x 4) to keep its centroid sub-pixel accurate and the
// rim anti-aliased.
inline constexpr int kSphereSamples = 4;

// Paints `paint` over `*out` by coverage. A fully covered pixel takes `paint` exactly (not
// out + (paint - out), which can differ from it in the last bit with what lies beneath), so what
// does not change between images is bit-identical in all of them.
inline void Cover(const cv::Vec3f& paint, float cover, cv::Vec3f* out) {
  if (cover >= 1)
    *out = paint;
  else if (cover > 0)
    *out += (paint - *out) * cover;
}

// The radiance of the environment seen along direction `r` (unit, .lp frame): the room, with its
// floor below `floor.elevation_deg` and its windows over both. Never the lamp.
Eigen::Vector3d EnvironmentRadiance(const EnvironmentSpec& env, const Eigen::Vector3d& r);

// The lamp's part of a chrome pixel, sampled finely (kLampSamples per side): its mean over the
// pixel (lamp_radiance x the share of the pixel it covers) and where in the pixel it lies.
struct LampPart {
  float value = 0;              // Added to every channel of the pixel.
  double x = 0, y = 0;          // Its centroid (image coordinates, pixel centres at integers).
  double var_x = 0, var_y = 0;  // Its spread about the centroid (px^2).
};
inline constexpr int kLampSamples = 32;

// A chrome sphere's mean colour over pixel (col, row) and the fraction of it the sphere covers:
// at each sub-sample, reflectance x the environment (none: black) along the mirrored view ray
// r = 2 (n.v) n - v, plus lamp_radiance where r is within lamp_radius_deg of the light. With
// `lamp`, the lamp is left out of `colour` and measured apart into *lamp, on kLampSamples^2
// sub-samples where it may touch the pixel (a lamp's disc is often a fraction of a pixel, and a
// lens's blur spreads it from where in the pixel it lies: lens_blur.h).
float ChromePixel(const SphereSpec& s, const EnvironmentSpec* env, int col, int row,
                  const Eigen::Vector3d& light_in_camera, Eigen::Vector3f* colour,
                  LampPart* lamp = nullptr);

// Every sphere's backdrop, painted over the object before any ball is drawn (so a backdrop never
// hides a neighbouring ball). The same in every image. `image` may extend `pad` pixels beyond
// the frame on every side (image coordinates stay the frame's: pixel (c, r) is at (c + pad,
// r + pad) there).
void DrawBackdrops(const std::vector<SphereSpec>& spheres, cv::Mat* image, int pad = 0);

// The sphere's stand, painted over its ball (and everything else) with anti-aliased edges.
void DrawStand(const SphereSpec& s, cv::Mat* image, int pad = 0);

// Whether any of pixel (col, row) may show the sphere's backdrop or stand (not object surface).
bool BackdropOrStandTouches(const SphereSpec& s, int col, int row);

}  // namespace ptm::sim
