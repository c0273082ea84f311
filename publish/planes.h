// From a float model to the compact form's 8-bit planes at full size: each plane's range
// (its scale and bias), then every pixel quantised into the layout's images.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "model/model.h"
#include "model/model_rows.h"
#include "publish/compact.h"

namespace ptm::publish {

// The float value of every plane of one pixel (layout.planes order): coefficients, chroma,
// the normal (render/derived.cpp's NormalFromPtm of its LuminancePtm), coverage.
void PlaneValues(const Model& model, size_t pixel, const Eigen::MatrixXf& hsh_to_ptm,
                 const uint8_t* coverage, const CompactLayout& layout, float* values);

// The valid pixels of `band`, which holds the model's rows row0, row0 + step, ...: 1 where
// `coverage` (full size) says so, else where the band's coverage channel does; null (every
// pixel valid) without either. Fills and returns `storage`.
const uint8_t* BandCoverage(const Model& band, const std::vector<uint8_t>* coverage, int row0,
                            int step, std::vector<uint8_t>* storage);

// Sets each coefficient and chroma plane's scale and bias from its range over the valid pixels
// (BandCoverage) of every 2nd row and column, its `clip_fraction` lowest and highest values
// (a histogram of every 4th row and column) left out (clamped when quantised): bias = low end,
// scale = high - low (0 for a constant plane). Reads the rows it samples, a band at a time.
void SetPlaneRanges(ModelRows& rows, const std::vector<uint8_t>* coverage, CompactLayout* layout,
                    double clip_fraction = 1e-4);

// The layout's images of `model`'s rows (a band) into `images`, CV_8UC3 (or CV_8UC1 for one
// plane), planes in R, G, B; an image with a low_image is CV_16U (its 16-bit values;
// WriteTiles splits their bytes) and its low image is left empty. Images of the right size
// and type are overwritten in place (a band's buffers reused for the next).
void QuantiseImages(const Model& model, const uint8_t* coverage, const CompactLayout& layout,
                    std::vector<cv::Mat>* images);

// byte -> value of one plane.
inline float Dequantise(const CompactPlane& p, int byte) {
  return static_cast<float>(byte / 255.0 * p.scale + p.bias);
}

}  // namespace ptm::publish
