#include "register/features.h"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr double kClaheClip = 3.0;  // CLAHE clip limit: local contrast, tamed in flat regions.
constexpr int kClaheTiles = 8;      // CLAHE tiles per side.
constexpr double kStaticPx = 1.0;   // A model moving nothing further (over 1000 px) is static.

cv::Ptr<cv::Feature2D> MakeDetector(const FeatureOptions& o) {
  if (o.detector == "orb") return cv::ORB::create(o.max_features);
  if (o.detector == "akaze") return cv::AKAZE::create();
  return cv::SIFT::create(o.max_features);
}

// The strongest `count` keypoints (AKAZE has no limit of its own).
void KeepStrongest(int count, std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors) {
  if (static_cast<int>(keypoints->size()) <= count) return;
  std::vector<int> order(keypoints->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return (*keypoints)[a].response > (*keypoints)[b].response; });
  order.resize(static_cast<size_t>(count));
  std::vector<cv::KeyPoint> kept;
  cv::Mat kept_d(count, descriptors->cols, descriptors->type());
  for (int k = 0; k < count; ++k) {
    kept.push_back((*keypoints)[order[k]]);
    descriptors->row(order[k]).copyTo(kept_d.row(k));
  }
  *keypoints = std::move(kept);
  *descriptors = kept_d;
}
}  // namespace

void CheckFeatureOptions(const FeatureOptions& o) {
  if (o.detector != "akaze" && o.detector != "orb" && o.detector != "sift")
    throw UsageError("--detector '" + o.detector + "': akaze, orb or sift");
  if (o.motion != "similarity" && o.motion != "affine")
    throw UsageError("--feature-motion '" + o.motion + "': similarity or affine");
  if (o.max_features < 10) throw UsageError("--max-features must be at least 10");
  if (!(o.ratio > 0 && o.ratio <= 1)) throw UsageError("--ratio must be in (0, 1]");
  if (!(o.ransac_px > 0)) throw UsageError("--ransac-px must be positive");
  if (o.min_inliers < 3) throw UsageError("--min-inliers must be at least 3");
}

FeatureSet DetectFeatures(const std::vector<cv::Mat>& channels, const cv::Mat& mask,
                          const FeatureOptions& o) {
  FeatureSet set;
  const cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(kClaheClip, cv::Size(kClaheTiles, kClaheTiles));
  const cv::Ptr<cv::Feature2D> detector = MakeDetector(o);
  for (const cv::Mat& channel : channels) {
    cv::Mat normalised, descriptors;
    clahe->apply(channel, normalised);
    std::vector<cv::KeyPoint> keypoints;
    detector->detectAndCompute(normalised, mask, keypoints, descriptors);
    set.keypoints.insert(set.keypoints.end(), keypoints.begin(), keypoints.end());
    set.descriptors.push_back(descriptors);
  }
  KeepStrongest(o.max_features, &set.keypoints, &set.descriptors);
  return set;
}

FeatureMatch MatchFeatures(const FeatureSet& image, const FeatureSet& reference,
                           const FeatureOptions& o) {
  FeatureMatch m;
  if (image.keypoints.size() < 3 || reference.keypoints.size() < 3) {
    m.reason = "features: too few keypoints (" + std::to_string(image.keypoints.size()) + " here, " +
               std::to_string(reference.keypoints.size()) + " in the reference)";
    return m;
  }
  const int norm = image.descriptors.type() == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2;
  cv::BFMatcher matcher(norm);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(image.descriptors, reference.descriptors, knn, 2);
  std::vector<cv::Point2f> from, to;
  for (const auto& k : knn) {
    if (k.size() < 2 || k[0].distance >= o.ratio * k[1].distance) continue;
    from.push_back(image.keypoints[static_cast<size_t>(k[0].queryIdx)].pt);
    to.push_back(reference.keypoints[static_cast<size_t>(k[0].trainIdx)].pt);
  }
  m.matches = static_cast<int>(from.size());
  if (m.matches < o.min_inliers) {
    m.reason = "features: " + std::to_string(m.matches) + " matches pass the ratio test (need " +
               std::to_string(o.min_inliers) + ")";
    return m;
  }
  std::vector<uchar> inlier;
  auto estimate = [&] {
    return o.motion == "affine"
               ? cv::estimateAffine2D(from, to, inlier, cv::RANSAC, o.ransac_px, 4000, 0.999)
               : cv::estimateAffinePartial2D(from, to, inlier, cv::RANSAC, o.ransac_px, 4000, 0.999);
  };
  cv::Mat a = estimate();
  if (o.reject_static && !a.empty() &&
      CornerDisplacement(FromMat(a), cv::Matx33d::eye(), {1000, 1000}).max_px < kStaticPx) {
    // The background that does not turn: set its matches aside and find what turned.
    std::vector<cv::Point2f> f2, t2;
    for (size_t k = 0; k < inlier.size(); ++k)
      if (!inlier[k]) f2.push_back(from[k]), t2.push_back(to[k]);
    from.swap(f2), to.swap(t2);
    a = from.size() >= static_cast<size_t>(o.min_inliers) ? estimate() : cv::Mat();
  }
  for (size_t k = 0; k < inlier.size(); ++k)
    if (inlier[k]) m.image_px.push_back(from[k]), m.reference_px.push_back(to[k]);
  m.inliers = static_cast<int>(m.image_px.size());
  if (a.empty() || m.inliers < o.min_inliers) {
    m.reason = "features: " + std::to_string(m.inliers) + " RANSAC inliers of " +
               std::to_string(m.matches) + " matches (need " + std::to_string(o.min_inliers) + ")";
    return m;
  }
  m.reference_from_image = FromMat(a);
  m.ok = true;
  return m;
}

}  // namespace ptm::reg
