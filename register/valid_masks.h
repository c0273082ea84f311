// Validity masks of the registered images (docs/register.md, "Validity masks"): where, in the
// reference frame, each registered image holds what its camera saw of the object. A registered
// pixel is valid when every source pixel its resampling weighs was inside the photograph and
// valid there: not beyond the frame, not in the static surround (camera pixels that show the
// same thing whatever the turn), inside the turning disc when one is given, and valid in the
// image's own mask (a manifest's valid_mask, from `ptm capture --mask`).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace ptm::reg {

// A disc in reference pixels (--disc x,y,r): the part of the scene that turns with the object.
struct Disc {
  Eigen::Vector2d center_px{0, 0};
  double radius_px = 0;
};

// The source pixels an interpolation weighs about a position x: floor(x) - before ..
// floor(x) + after, on OpenCV's grid of 1/32 pixel; at a whole position only that pixel (the
// other weights are 0 there).
struct KernelSupport {
  int before = 1, after = 2;
};
// linear: 0, 1; cubic: 1, 2; lanczos: 3, 4 (OpenCV's INTER_LANCZOS4 has 8 taps).
KernelSupport SupportOf(const std::string& interpolation);

// The pixels of the reference frame (`size`) that the resampling by `reference_from_image`
// (cv::warpAffine or warpPerspective, without WARP_INVERSE_MAP) takes from inside the source
// image (`source_size`) and only from pixels valid in `source_valid` (CV_8U of source_size,
// non-zero valid; empty: every pixel). CV_8U, 255 valid.
cv::Mat ValidInReference(const cv::Mat& source_valid, cv::Size source_size, cv::Size size,
                         const cv::Matx33d& reference_from_image, KernelSupport support);

// One image's valid source pixels (CV_8U, 255 valid, image frame, full size): `own` (its own
// mask, or empty), less `static_full` (the static region, camera pixels, full size, non-zero
// static; or empty), and inside `disc` (reference pixels) once taken into the reference frame
// by `reference_from_image`.
cv::Mat SourceValidity(const cv::Mat& own, const cv::Mat& static_full,
                       const std::optional<Disc>& disc, const cv::Matx33d& reference_from_image,
                       cv::Size size);

// The disc as a mask of `size` (255 inside: pixel centres within the radius).
cv::Mat DiscMask(const Disc& disc, cv::Size size);

}  // namespace ptm::reg
