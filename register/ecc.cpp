#include "register/ecc.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <vector>

#include "register/transform.h"

namespace ptm::reg {
namespace {
// Coarse levels smaller than this (shorter side, pixels) carry too little to correlate.
constexpr int kMinLevelSide = 24;

void BuildPyramid(const cv::Mat& image, int levels, bool mask, std::vector<cv::Mat>* out) {
  out->assign(1, image);
  for (int l = 1; l < levels; ++l) {
    cv::Mat down;
    // Masks are subsampled (pixel w of a level is pixel 2w below it, as pyrDown's), so a mask
    // full of small holes (shadows) keeps its valid pixels at the coarse levels.
    if (mask)
      cv::resize(out->back(), down, cv::Size((out->back().cols + 1) / 2, (out->back().rows + 1) / 2),
                 0, 0, cv::INTER_NEAREST);
    else
      cv::pyrDown(out->back(), down);
    out->push_back(down);
  }
}
// A shift by (x, y) as a 3x3 transform.
cv::Matx33d Shift(double x, double y) { return {1, 0, x, 0, 1, y, 0, 0, 1}; }

// ECC works on whole images: crop the moving image to its mask's bounding box and the fixed
// image to where that box comes from under `start` (with a margin for the motion ECC may
// still make), which is the same problem on fewer pixels.
struct Crop {
  cv::Rect fixed, moving;
};
Crop CropFor(const cv::Mat& fixed, const cv::Mat& moving, const cv::Mat& mask,
             const cv::Matx33d& start) {
  const cv::Rect moving_all(0, 0, moving.cols, moving.rows), fixed_all(0, 0, fixed.cols, fixed.rows);
  Crop c{fixed_all, moving_all};
  if (mask.empty()) return c;
  const int margin = 16 + std::max(moving.cols, moving.rows) / 20;
  const cv::Rect box = cv::boundingRect(mask);
  c.moving = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin,
                      box.height + 2 * margin) & moving_all;
  const cv::Matx33d image_from_reference = start.inv();
  std::vector<cv::Point2f> corners;
  for (const cv::Point2d& p : {cv::Point2d(box.x, box.y), cv::Point2d(box.x + box.width, box.y),
                               cv::Point2d(box.x, box.y + box.height),
                               cv::Point2d(box.x + box.width, box.y + box.height)})
    corners.push_back(Apply(image_from_reference, p));
  const cv::Rect pre = cv::boundingRect(corners);
  c.fixed = cv::Rect(pre.x - margin, pre.y - margin, pre.width + 2 * margin,
                     pre.height + 2 * margin) & fixed_all;
  if (c.fixed.area() == 0) c.fixed = fixed_all;
  return c;
}
}  // namespace

std::string ToString(Motion m) {
  switch (m) {
    case Motion::kTranslation: return "translation";
    case Motion::kEuclidean: return "euclidean";
    case Motion::kAffine: return "affine";
    case Motion::kHomography: return "homography";
  }
  return "euclidean";
}

bool ParseMotion(const std::string& text, Motion* m) {
  for (Motion k : {Motion::kTranslation, Motion::kEuclidean, Motion::kAffine, Motion::kHomography})
    if (text == ToString(k)) return *m = k, true;
  return false;
}

int ToOpenCv(Motion m) {
  switch (m) {
    case Motion::kTranslation: return cv::MOTION_TRANSLATION;
    case Motion::kEuclidean: return cv::MOTION_EUCLIDEAN;
    case Motion::kAffine: return cv::MOTION_AFFINE;
    case Motion::kHomography: return cv::MOTION_HOMOGRAPHY;
  }
  return cv::MOTION_EUCLIDEAN;
}

EccResult RunEcc(const cv::Mat& fixed_full, const cv::Mat& moving_full, const cv::Mat& mask_full,
                 const cv::Matx33d& start_full, const EccOptions& options) {
  EccResult result;
  result.reference_from_image = start_full;
  if (!mask_full.empty() && cv::countNonZero(mask_full) == 0) {
    result.reason = "ECC: the mask is empty";
    return result;
  }
  const Crop crop = CropFor(fixed_full, moving_full, mask_full, start_full);
  const cv::Mat fixed = fixed_full(crop.fixed), moving = moving_full(crop.moving);
  const cv::Mat moving_mask = mask_full.empty() ? cv::Mat() : mask_full(crop.moving);
  // In cropped pixels: T_c = shift(-moving.tl) T shift(fixed.tl).
  const cv::Matx33d start = Shift(-crop.moving.x, -crop.moving.y) * start_full *
                            Shift(crop.fixed.x, crop.fixed.y);
  int levels = std::max(1, options.pyramid_levels);
  while (levels > 1 && std::min(fixed.rows, fixed.cols) >> (levels - 1) < kMinLevelSide) --levels;
  std::vector<cv::Mat> fixed_p, moving_p, mask_p;
  BuildPyramid(fixed, levels, false, &fixed_p);
  BuildPyramid(moving, levels, false, &moving_p);
  if (!moving_mask.empty()) BuildPyramid(moving_mask, levels, true, &mask_p);
  const bool homography = options.motion == Motion::kHomography;
  cv::Matx33d current = start;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  options.iterations, options.epsilon);
  for (int l = levels - 1; l >= 0; --l) {
    const double scale = 1.0 / (1 << l);
    cv::Mat warp;
    ToMat(PyramidTransform(current, scale), homography ? 3 : 2).convertTo(warp, CV_32F);
    try {
      result.score = cv::findTransformECC(fixed_p[l], moving_p[l], warp, ToOpenCv(options.motion),
                                          criteria, mask_p.empty() ? cv::noArray() : mask_p[l],
                                          options.smoothing);
    } catch (const cv::Exception& e) {
      result.reason = "ECC did not converge at pyramid level " + std::to_string(l) + ": " + e.err;
      return result;
    }
    if (!cv::checkRange(warp)) {
      result.reason = "ECC gave a non-finite transform at pyramid level " + std::to_string(l);
      return result;
    }
    current = PyramidTransform(FromMat(warp), 1 / scale);
    ++result.levels_run;
  }
  result.converged = true;
  result.reference_from_image =
      Shift(crop.moving.x, crop.moving.y) * current * Shift(-crop.fixed.x, -crop.fixed.y);
  return result;
}

}  // namespace ptm::reg
