// A fixed subset of pixels with every image's sample, gathered while the images stream by:
// the data for cross-validated basis selection and the residual statistics of the fit.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fit/fitter.h"
#include "fit/large_buffer.h"
#include "fit/samples.h"

namespace ptm {

struct SampleSet {
  std::vector<size_t> pixels;  // Pixel indices (row * width + col), on a regular grid.
  int channels = 3;
  int lights = 0;
  FloatBuffer values;          // [sample][light][channel], normalised.

  // About `count` pixels spread evenly over a width x height image.
  void Choose(int width, int height, int count, int channels, int lights);
  // Copies the samples of image `light` that lie in the rows [row0, row0 + band.rows) from
  // `band` (that image's rows, original depth) through `decoder`. Thread-safe across lights.
  void GatherBand(const cv::Mat& band, int row0, int rows, int width, int light, const SampleDecoder& decoder);
};

// Leave-one-out error of a per-channel fit with each basis, on the sample set (closed form:
// residual / (1 - leverage)). A basis needs terms + min_extra_lights lights to be eligible.
std::vector<BasisScore> ScoreBases(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                                   const FitOptions& options);

// Residuals of `model` against the samples at the capture lights; sample s is at pixel
// model_pixels[s] of the model, or at samples.pixels[s] when model_pixels is null.
void ResidualStatistics(const Model& model, const SampleSet& samples,
                        const std::vector<Eigen::Vector3d>& lights, FitSummary* summary,
                        const std::vector<size_t>* model_pixels = nullptr);

}  // namespace ptm
