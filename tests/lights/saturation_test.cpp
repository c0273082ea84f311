// The capture's clip level from its images (lights/saturation.h): a clipped lamp as JPEG rings
// below full scale and the level follows it; the same lamp lossless, a dark detail between
// two clipped areas, and 16-bit and float images keep the bit depth's level.
#include "lights/saturation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "lights/image_stack.h"

namespace ptm::lights {
namespace {

// Clipped lamps on a dark ground, 8-bit BGR: Gaussian spots (sigma 3 px) at four times full
// scale, so each clips over a disc of about 5 px radius, at sub-pixel offsets that differ per
// image (each image rings differently).
cv::Mat Lamps(int image) {
  cv::Mat out(96, 96, CV_8UC3);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) {
      double v = 20;
      for (int k = 0; k < 4; ++k) {
        const double x = 24 + 48 * (k % 2) + 0.37 * image, y = 24 + 48 * (k / 2) + 0.23 * image;
        v += 1000 * std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * 3.0 * 3.0));
      }
      out.at<cv::Vec3b>(r, c) = cv::Vec3b::all(cv::saturate_cast<uint8_t>(v));
    }
  return out;
}

cv::Mat Through(const cv::Mat& image, const std::string& ext, std::vector<int> params = {}) {
  std::vector<uchar> bytes;
  EXPECT_TRUE(cv::imencode(ext, image, bytes, params));
  return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
}

cv::Mat Grey(const cv::Mat& image) {
  return GreyCrop(image, cv::Rect(0, 0, image.cols, image.rows));
}

constexpr int kImages = 8;

TEST(ClipLevel, JpegRingingLowersTheLevelWithinTheRingingsDepth) {
  ClipEvidence evidence;
  // What rang: the JPEG's values where the lossless lamp is clipped.
  std::vector<int> deficits;
  for (int i = 0; i < kImages; ++i) {
    const cv::Mat lossless = Lamps(i);
    const cv::Mat jpeg = Through(lossless, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 95});
    AddClipEvidence(Grey(jpeg), jpeg.depth(), &evidence);
    const cv::Mat g = Grey(jpeg), truth = Grey(lossless);
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c)
        if (truth.at<float>(r, c) >= SaturationLevel(CV_8U))
          deficits.push_back(static_cast<int>(std::lround(255 * (1 - g.at<float>(r, c)))));
  }
  const ClipLevel level = EstimateClipLevel(evidence, CV_8U);
  std::sort(deficits.begin(), deficits.end());
  ASSERT_GT(deficits.back(), 0) << "the JPEG did not ring: the test says nothing";
  EXPECT_GE(level.depth_levels, 1) << level.note;
  // Never deeper than the deepest clipped pixel rang: the level censors nothing that was not
  // clipped for the ringing's sake.
  EXPECT_LE(level.depth_levels, deficits.back()) << level.note;
  EXPECT_NEAR(level.level, SaturationLevel(CV_8U) - level.depth_levels / 255.0, 1e-12);
  // It censors most of what rang below full scale: the quantile (95%) is of the ringing
  // between full-scale pixels, and a clipped area's edge rings deeper, so not all (measured:
  // 920 of 956, 96%, at 4 levels of at most 6; kCensoredShare leaves room for other codecs).
  constexpr double kCensoredShare = 0.8;
  long rang = 0, censored = 0;
  for (int d : deficits) rang += d > 0, censored += d > 0 && d <= level.depth_levels;
  EXPECT_GE(censored, kCensoredShare * static_cast<double>(rang)) << level.note;
}

TEST(ClipLevel, LosslessLampsKeepTheBitDepthsLevel) {
  ClipEvidence evidence;
  for (int i = 0; i < kImages; ++i) {
    const cv::Mat png = Through(Lamps(i), ".png");
    AddClipEvidence(Grey(png), png.depth(), &evidence);
  }
  const ClipLevel level = EstimateClipLevel(evidence, CV_8U);
  EXPECT_GT(level.full_scale, 0);
  EXPECT_EQ(level.between, 0);
  EXPECT_EQ(level.depth_levels, 0);
  EXPECT_EQ(level.level, SaturationLevel(CV_8U)) << level.note;
}

TEST(ClipLevel, ADarkDetailBetweenClippedAreasIsNotRinging) {
  // A window's two clipped panes with a one-pixel mullion 200 levels down between them.
  cv::Mat window(40, 40, CV_8UC3, cv::Scalar::all(20));
  window(cv::Rect(5, 5, 30, 30)).setTo(cv::Scalar::all(255));
  window.col(20).rowRange(5, 35).setTo(cv::Scalar::all(55));
  ClipEvidence evidence;
  AddClipEvidence(Grey(window), CV_8U, &evidence);
  const ClipLevel level = EstimateClipLevel(evidence, CV_8U);
  EXPECT_GT(level.details, 0);
  EXPECT_EQ(level.level, SaturationLevel(CV_8U)) << level.note;
}

TEST(ClipLevel, SixteenBitAndFloatImages) {
  cv::Mat lamps16;
  Lamps(0).convertTo(lamps16, CV_16U, 257);
  const cv::Mat png = Through(lamps16, ".png");
  ASSERT_EQ(png.depth(), CV_16U);
  ClipEvidence evidence;
  AddClipEvidence(Grey(png), png.depth(), &evidence);
  EXPECT_GT(evidence.deficits.at(0), 0);
  EXPECT_EQ(EstimateClipLevel(evidence, CV_16U).level, SaturationLevel(CV_16U));
  EXPECT_FALSE(std::isfinite(EstimateClipLevel(ClipEvidence{}, CV_32F).level));
}

}  // namespace
}  // namespace ptm::lights
