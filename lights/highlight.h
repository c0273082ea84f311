// Finding the highlight on one sphere in one image, in closed form.
//
// The highlight is looked for in (image - median over images) inside the disc, so what does
// not move from image to image (dust, a label, a reflection of a fixed lamp) cancels. Blobs are
// the connected regions above a noise-aware threshold; a blob whose half-peak area is a large
// share of the disc is a plateau (a window's reflection, the object shining through a crack,
// overexposure) and is not taken for the highlight. Of the rest the one with the most energy
// wins, and a second one with a comparable share makes the result ambiguous. When nothing
// compact stands out (a white ball, whose diffuse shading changes over the whole disc), the
// blobs are looked for again in the image less its Lambertian shading (ambient +
// max(0, n . d), fitted robustly), which linear light makes a model of the physics.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>

namespace ptm::lights {

struct HighlightOptions {
  double min_contrast = 0.04;    // Least peak above the median (full scale 1).
  double noise_factor = 6;       // ...and at least this many robust noise deviations.
  double max_area = 0.05;        // Largest half-peak area, as a share of the disc.
  double ambiguous_ratio = 0.3;  // Second blob's energy share that makes the result ambiguous.
  double saturation = HUGE_VAL;  // Grey level counted as saturated (image_stack.h).
  double rim_margin_px = 1.5;    // Pixels this close to the outline are left out (rim blending).
};

struct Blob {
  Eigen::Vector2d centroid_px{0, 0};  // Weighted by (value - peak/4), image pixels.
  Eigen::Vector2i peak_px{0, 0};
  double peak = 0;       // Largest (image - median).
  double energy = 0;     // Sum of (image - median) over the blob.
  int area_half = 0;     // Pixels at or above half the peak.
  int saturated = 0;     // Saturated pixels.
  double radius_px = 0;  // Radius of a disc with the area at or above a quarter of the peak.
  bool cut = false;      // Touches an edge of the crop beyond which the disc goes on (the
                         // image border): its centroid is not the highlight's centre.
  bool hidden = false;   // Touches pixels where the median is saturated (a window's
                         // reflection): part of it may lie there unseen.
};

struct HighlightObservation {
  bool found = false;
  bool ambiguous = false;
  int blobs = 0;             // Highlight-like blobs (plateaus excluded).
  int plateaus = 0;          // Blobs rejected as too large.
  double second_ratio = 0;   // Energy of the runner-up over the winner's.
  double concentration = 0;  // The winner's share of the energy of every blob and plateau.
  double noise = 0;          // Robust deviation of (image - median) in the disc.
  double background = 0;     // Median image value in the disc.
  // Found once the diffuse shading was taken away (a white ball's hid it in the change), the
  // shading being ambient + max(0, n . diffuse):
  bool shading_removed = false;
  double ambient = 0;
  Eigen::Vector3d diffuse{0, 0, 0};
  Blob best;
};

// `grey` and `median` are CV_32F crops (full scale 1) whose top-left is at `offset` in image
// pixels; `geom` = {cx, cy, r} of the outline in image pixels.
HighlightObservation FindHighlight(const cv::Mat& grey, const cv::Mat& median, cv::Point offset,
                                   const Eigen::Vector3d& geom, const HighlightOptions& options);

// The disc's pixels (CV_8U 255) within r - margin of the centre, in crop coordinates.
cv::Mat DiscMask(cv::Size crop, cv::Point offset, const Eigen::Vector3d& geom, double margin_px);

}  // namespace ptm::lights
