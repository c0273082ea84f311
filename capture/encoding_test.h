// The Lambertian test: whether photographs' values are linear light or sRGB-encoded, decided
// by the data, for files whose tags say nothing (capture/encoding.h). A matte surface is
// Lambertian in linear light only, so both readings of the samples are fitted, pixel by pixel,
// with pure Lambertian shading I = b . l (no offset, which would hide part of a gamma curve),
// on each pixel's lit, unclipped samples; the reading with the smaller median relative
// residual wins when it wins by a margin. Specular, metallic or shadowed captures bend both
// readings: a win within the margin is no verdict.
//
// One implementation for every stage: `ptm capture` (and `ptm fit` given an .lp) on the
// photographs as they are, `ptm register` on its aligned coarse copies of a turntable capture.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/encoding.h"

namespace ptm {

struct LambertianTest {
  double mismatch_linear = 1;  // Median relative RMS residual, the values read as linear light.
  double mismatch_srgb = 1;    // The same, the values decoded from sRGB.
  long pixels = 0;             // Pixels with enough lit, unclipped samples to judge.
  bool conclusive = false;     // One reading explains the capture by the margin, on enough pixels.
  Encoding verdict;            // The better reading (source: the numbers), when conclusive.
  std::string Report() const;  // "Lambertian test: mismatch 0.124 as linear, 0.162 decoded from sRGB: linear".
};

// Samples (p pixels x m images, row-major, code values 0..1 of one channel) lit by `lights`
// (m unit vectors in the object frame).
LambertianTest RunLambertianTest(const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& samples,
                                 const std::vector<Eigen::Vector3d>& lights);

// The same on whole photographs (any depth, 1 or 3 channels, all the same size, aligned),
// reduced to a grey copy of about 128 px on the longer side; `valid` (optional, 8-bit, the
// images' size) marks the pixels to use.
LambertianTest RunLambertianTest(const std::vector<cv::Mat>& images, const std::vector<Eigen::Vector3d>& lights,
                                 const cv::Mat& valid = cv::Mat());

// The longer side the whole-image test reduces to.
inline constexpr int kLambertianTestPx = 128;

}  // namespace ptm
