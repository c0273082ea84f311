// From a float model to the compact form's 8-bit planes at full size: each plane's range
// (its scale and bias), then every pixel quantised into the layout's images.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "model/model.h"
#include "publish/compact.h"

namespace ptm::publish {

// The float value of every plane of one pixel (layout.planes order): coefficients, chroma,
// the normal (render/derived.cpp's NormalFromPtm of its LuminancePtm), coverage.
void PlaneValues(const Model& model, size_t pixel, const Eigen::MatrixXf& hsh_to_ptm,
                 const uint8_t* coverage, const CompactLayout& layout, float* values);

// Sets each coefficient and chroma plane's scale and bias from its range over the pixels
// `coverage` marks valid (all when null), its `clip_fraction` lowest and highest values left
// out (clamped when quantised): bias = low end, scale = high - low (0 for a constant plane).
void SetPlaneRanges(const Model& model, const uint8_t* coverage, CompactLayout* layout,
                    double clip_fraction = 1e-4);

// The layout's images at full size, CV_8UC3 (or CV_8UC1 for one plane), planes in R, G, B;
// an image with a low_image is CV_16U (its 16-bit values; WriteTiles splits their bytes) and
// its low image is left empty.
std::vector<cv::Mat> QuantiseImages(const Model& model, const uint8_t* coverage,
                                    const CompactLayout& layout);

// byte -> value of one plane.
inline float Dequantise(const CompactPlane& p, int byte) {
  return static_cast<float>(byte / 255.0 * p.scale + p.bias);
}

}  // namespace ptm::publish
