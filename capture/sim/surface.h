// The object in its own frame at the reference pose: height field, normals and albedo on the
// pixel grid, evaluated analytically (features and noise have closed-form gradients, so the truth
// normals are exact, not finite differences).
#pragma once

#include <opencv2/core.hpp>

#include "capture/sim/scene.h"

namespace ptm::sim {

struct ObjectMaps {
  cv::Mat height;    // CV_32F, pixels, height_scale applied.
  cv::Mat height_t;  // Its transpose (the shadow sweep walks it for lights near the x axis).
  cv::Mat normal;    // CV_32FC3, unit (x right, y UP, z toward the camera).
  cv::Mat albedo;    // CV_32FC3, linear RGB in [0, 1] (channel 0 is red).
};

// Multi-threaded over rows. Deterministic for a given scene (the seed drives the noise).
ObjectMaps BuildObjectMaps(const Scene& scene);

}  // namespace ptm::sim
