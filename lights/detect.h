// Finding glossy spheres with no hint: circle candidates from a Hough transform of the
// per-pixel median and maximum images, each kept only when its rim stands out all round (where
// it is inside the image) and most images show one compact highlight inside it.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ptm::lights {

struct DetectOptions {
  int max_spheres = 4;                   // Most spheres kept.
  double min_radius_px = 12;             // Radius range looked for, full-resolution pixels.
  double max_radius_px = 0;              // 0: half the shorter image side.
  std::vector<cv::Rect> regions;         // Centres must lie in one of these (empty: anywhere).
  double min_highlight_fraction = 0.25;  // Share of images with a compact highlight inside.
  double min_edge_support = 0.35;        // Share of rays around the circle with a clear rim.
  double min_highlight_contrast = 0.04;  // As HighlightOptions::min_contrast.
  double max_highlight_area = 0.05;      // As HighlightOptions::max_area.
  int depth = CV_8U;                     // The photographs' depth (the rim threshold's floor).
};

struct DetectedSphere {
  Eigen::Vector3d geom{0, 0, 0};  // {cx, cy, r}, full-resolution pixels.
  double highlight_fraction = 0;
  double edge_support = 0;
  double score = 0;  // highlight_fraction * edge_support.
};

// Whether a scored candidate passes detection's thresholds (a rim on enough of its outline and
// a compact highlight in enough of the images); overlapping good ones keep the best.
bool IsGoodCandidate(const DetectedSphere& s, const DetectOptions& options);

// Whether two circles {cx, cy, r} overlap (their centres closer than their radii together).
bool CirclesOverlap(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

struct DetectReport {
  int candidates = 0;                  // Circles the Hough transform proposed.
  DetectedSphere best_rejected;        // The best-scoring circle that was not kept.
  std::vector<DetectedSphere> scored;  // Every candidate with its scores, best first.
  cv::Mat median;                      // The stack's median (CV_32F, full scale 1).
};

// `stack`: grey images downsampled by `scale` (CV_16U, full scale 65535, from
// GreyDownsampled); `image_size` is the full-resolution size. Returns the kept spheres, best
// first, possibly none.
std::vector<DetectedSphere> DetectSpheres(const std::vector<cv::Mat>& stack, double scale,
                                          cv::Size image_size, const DetectOptions& options,
                                          DetectReport* report);

// The scale detection works at, 1 / k for a whole k: about 1024 pixels on the longer side,
// but fine enough that the smallest sphere spans at least 6 pixels of radius.
double DetectScale(cv::Size image_size, double min_radius_px);

}  // namespace ptm::lights
