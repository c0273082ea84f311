#include "register/valid_masks.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace ptm::reg {
namespace {
constexpr int kSubpixel =
    32;  // OpenCV's warps place a sample on a grid of 1/32 pixel (INTER_BITS 5).
constexpr double kFar = 1e9;  // Positions beyond this are outside any image.

// The first and last source pixel the kernel weighs about position p (one axis); false when
// they are not all inside 0..n-1.
bool Taps(double p, int n, KernelSupport k, int* lo, int* hi) {
  if (!(std::abs(p) < kFar)) return false;
  const long q = std::lround(p * kSubpixel);
  const long whole = q >= 0 ? q / kSubpixel : -((-q + kSubpixel - 1) / kSubpixel);  // floor
  const bool exact = q == whole * kSubpixel;
  const long first = exact ? whole : whole - k.before, last = exact ? whole : whole + k.after;
  if (first < 0 || last >= n) return false;
  *lo = static_cast<int>(first), *hi = static_cast<int>(last);
  return true;
}
}  // namespace

KernelSupport SupportOf(const std::string& interpolation) {
  if (interpolation == "linear") return {0, 1};
  if (interpolation == "lanczos") return {3, 4};
  return {1, 2};
}

cv::Mat ValidInReference(const cv::Mat& source_valid, cv::Size source_size, cv::Size size,
                         const cv::Matx33d& reference_from_image, KernelSupport support) {
  const cv::Matx33d a = reference_from_image.inv();  // image_from_reference
  const bool projective = a(2, 0) != 0 || a(2, 1) != 0 || a(2, 2) != 1;
  // Invalid source pixels counted by an integral image: a rectangle of taps is all valid when
  // its count is 0.
  cv::Mat invalid_sum;
  if (!source_valid.empty()) {
    cv::Mat invalid;
    cv::compare(source_valid, 0, invalid, cv::CMP_EQ);
    cv::integral(invalid / 255, invalid_sum, CV_32S);
  }
  cv::Mat out(size, CV_8U, cv::Scalar(0));
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      uint8_t* o = out.ptr<uint8_t>(y);
      for (int x = 0; x < size.width; ++x) {
        double px = a(0, 0) * x + a(0, 1) * y + a(0, 2), py = a(1, 0) * x + a(1, 1) * y + a(1, 2);
        if (projective) {
          const double w = a(2, 0) * x + a(2, 1) * y + a(2, 2);
          if (!(w > 0)) continue;
          px /= w, py /= w;
        }
        int x0, x1, y0, y1;
        if (!Taps(px, source_size.width, support, &x0, &x1) ||
            !Taps(py, source_size.height, support, &y0, &y1))
          continue;
        if (!invalid_sum.empty()) {
          const int bad = invalid_sum.at<int>(y1 + 1, x1 + 1) - invalid_sum.at<int>(y0, x1 + 1) -
                          invalid_sum.at<int>(y1 + 1, x0) + invalid_sum.at<int>(y0, x0);
          if (bad != 0) continue;
        }
        o[x] = 255;
      }
    }
  });
  return out;
}

cv::Mat SourceValidity(const cv::Mat& own, const cv::Mat& static_full,
                       const std::optional<Disc>& disc, const cv::Matx33d& reference_from_image,
                       cv::Size size) {
  cv::Mat valid = own.empty() ? cv::Mat(size, CV_8U, cv::Scalar(255)) : own.clone();
  if (!static_full.empty()) valid.setTo(0, static_full);
  if (!disc) return valid;
  const cv::Matx33d& m = reference_from_image;
  const double r2 = disc->radius_px * disc->radius_px;
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      uint8_t* v = valid.ptr<uint8_t>(y);
      for (int x = 0; x < size.width; ++x) {
        const double w = m(2, 0) * x + m(2, 1) * y + m(2, 2);
        const double qx = (m(0, 0) * x + m(0, 1) * y + m(0, 2)) / w - disc->center_px.x();
        const double qy = (m(1, 0) * x + m(1, 1) * y + m(1, 2)) / w - disc->center_px.y();
        if (!(qx * qx + qy * qy <= r2)) v[x] = 0;
      }
    }
  });
  return valid;
}

cv::Mat DiscMask(const Disc& disc, cv::Size size) {
  return SourceValidity(cv::Mat(), cv::Mat(), disc, cv::Matx33d::eye(), size);
}

}  // namespace ptm::reg
