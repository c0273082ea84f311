// Feature-based registration: keypoints (AKAZE, ORB or SIFT) on locally contrast-normalised
// chromaticity (colour) or grey images, ratio-test matching and RANSAC for a similarity or an affine transform. For large
// motion (any rotation: the detectors are rotation invariant) and as ECC's starting point.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

namespace ptm::reg {

struct FeatureOptions {
  std::string detector = "sift";  // akaze | orb | sift.
  int max_features = 3000;        // Most keypoints per image (strongest first).
  double ratio = 0.8;             // Lowe's ratio test: best match closer than this x second best.
  std::string motion = "similarity";  // RANSAC model: similarity | affine.
  double ransac_px = 3;           // RANSAC inlier threshold, working pixels.
  int min_inliers = 8;            // Fewer inliers: the match has failed.
  bool reject_static = false;     // A model within 1 px of identity is a static background:
                                  // drop its inliers and look again (turntable captures).
};

// One image's keypoints and descriptors (working pixels).
struct FeatureSet {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

// `channels`: 8-bit images (prepare.h FeatureImages), keypoints of all pooled; `mask`: CV_8U or
// empty (where to look).
FeatureSet DetectFeatures(const std::vector<cv::Mat>& channels, const cv::Mat& mask,
                          const FeatureOptions& options);

struct FeatureMatch {
  bool ok = false;
  std::string reason;                                     // Why not.
  cv::Matx33d reference_from_image = cv::Matx33d::eye();  // image -> reference.
  int matches = 0, inliers = 0;                           // After the ratio test; RANSAC inliers.
  std::vector<cv::Point2f> image_px, reference_px;        // The inlier pairs.
};

// Matches `image` against `reference` and fits the RANSAC model.
FeatureMatch MatchFeatures(const FeatureSet& image, const FeatureSet& reference,
                           const FeatureOptions& options);

// Throws UsageError for an unknown detector or motion.
void CheckFeatureOptions(const FeatureOptions& options);

}  // namespace ptm::reg
