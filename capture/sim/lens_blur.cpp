#include "capture/sim/lens_blur.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace ptm::sim {
namespace {

// The share of a Gaussian (mean, deviation sd) over each pixel [j - 1/2, j + 1/2] from j0 on.
void PixelShares(double mean, double sd, int j0, int count, std::vector<double>* shares) {
  shares->resize(count);
  auto cdf = [&](double x) { return 0.5 * std::erfc(-(x - mean) / (sd * std::numbers::sqrt2)); };
  double below = cdf(j0 - 0.5);
  for (int k = 0; k < count; ++k) {
    const double above = cdf(j0 + k + 0.5);
    (*shares)[k] = above - below;
    below = above;
  }
}

}  // namespace

void SplatGains(const std::vector<LampSplat>& splats, cv::Size size, cv::Mat* gains) {
  gains->create(size, CV_32FC3);
  gains->setTo(cv::Scalar::all(0));
  for (const LampSplat& s : splats) gains->at<cv::Vec3f>(s.row, s.col) = cv::Vec3f(1, 1, 1);
}

void ApplyLensBlur(const BlurSpec& blur, const std::vector<LampSplat>& splats, const cv::Mat& gains,
                   cv::Mat* image) {
  const double sigma = blur.sigma_px;
  const int half = BlurReachPx(blur);
  for (const LampSplat& s : splats) {
    const cv::Vec3f g = gains.at<cv::Vec3f>(s.row, s.col);
    image->at<cv::Vec3f>(s.row, s.col) -= g * s.part.value;
  }
  cv::GaussianBlur(*image, *image, cv::Size(2 * half + 1, 2 * half + 1), sigma, sigma,
                   cv::BORDER_REFLECT);
  std::vector<double> wx, wy;
  for (const LampSplat& s : splats) {
    const cv::Vec3f v = gains.at<cv::Vec3f>(s.row, s.col) * s.part.value;
    const int x0 = static_cast<int>(std::lround(s.part.x)) - half - 1,
              y0 = static_cast<int>(std::lround(s.part.y)) - half - 1, n = 2 * half + 3;
    PixelShares(s.part.x, std::sqrt(sigma * sigma + s.part.var_x), x0, n, &wx);
    PixelShares(s.part.y, std::sqrt(sigma * sigma + s.part.var_y), y0, n, &wy);
    for (int i = 0; i < n; ++i) {
      const int r = y0 + i;
      if (r < 0 || r >= image->rows) continue;
      cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
      for (int j = 0; j < n; ++j) {
        const int c = x0 + j;
        if (c < 0 || c >= image->cols) continue;
        out[c] += v * static_cast<float>(wy[i] * wx[j]);
      }
    }
  }
}

}  // namespace ptm::sim
