// Bloom and star-shaped flare around saturated highlights (docs/simulator.md, `flare`): the lens
// spreads a little of a very bright source's light into a soft halo and into thin streaks (the
// diffraction spikes of the aperture's blades). Only the excess over the threshold spreads, so a
// scene without pixels that will clip is unchanged.
#pragma once

#include <opencv2/core.hpp>

#include "capture/sim/scene.h"

namespace ptm::sim {

// Adds the halo and the streaks of every pixel whose linear signal (CV_32FC3) exceeds
// `flare.threshold` in some channel. Sparse: the cost grows with the number of such pixels (and
// their bounding box for the halo), not with the image. Deterministic (single-threaded, fixed
// order).
void ApplyFlare(const FlareSpec& flare, cv::Mat* image);

}  // namespace ptm::sim
