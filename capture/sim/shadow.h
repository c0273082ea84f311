// Cast shadows of a height field under a distant light.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace ptm::sim {

// The lit fraction (CV_32F, 0 in shadow, 1 lit) of every pixel of `height` (CV_32F, pixels) under
// the distant light `light` (unit, x right, y UP, z toward the camera, same frame as the height
// field). A pixel is in shadow when the ray from it toward the light passes under the surface:
// max over s > 0 of h(p + s d) - s tan(elevation) > h(p), d the light's direction in the image.
//
// Cost O(pixels) per light, not O(pixels x ray length): a sweep from the side facing the light
// carries the running horizon M(p) = max(h, M)(p + u) - |u| tan(elevation) one step u at a time
// (u advances one pixel along the dominant axis, interpolated linearly across the other). The
// edge is softened over about one pixel along the light so shadows do not alias. The grid's
// edge casts no shadow (nothing lies beyond it). Lights at the zenith or below the horizon give
// all ones (Lambert's max(0, n.l) already darkens the latter). `height_t` is the transpose of
// `height`: lights closer to the x axis sweep it, so memory is always walked along rows. Writes
// `lit` (CV_32F, the size of `height`); `scratch` holds the transposed sweep. Both buffers are
// reused when they already have the right size.
void ComputeLitMap(const cv::Mat& height, const cv::Mat& height_t, const Eigen::Vector3d& light,
                   cv::Mat* lit, cv::Mat* scratch);

}  // namespace ptm::sim
