// A fixed subset of pixels with every image's sample, gathered while the images stream by:
// the data for cross-validated basis selection and the residual statistics of the fit.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fit/fitter.h"
#include "model/large_buffer.h"
#include "fit/samples.h"

namespace ptm {

struct SampleSet {
  std::vector<size_t> pixels;  // Pixel indices (row * width + col), sorted.
  // Samples a validity mask leaves out (the camera did not see them) are NaN; every reader of
  // the values leaves them out.
  int width = 0, height = 0;   // The image's.
  int channels = 3;
  int lights = 0;
  FloatBuffer values;          // [sample][light][channel], normalised.

  // About `count` pixels spread evenly over a width x height image.
  void Choose(int width, int height, int count, int channels, int lights);
  // At most about `count` pixels spread evenly over `rect` (clipped to the image).
  void ChooseRegion(int width, int height, const cv::Rect& rect, int count, int channels, int lights);
  // At most about `count` pixels spread evenly over the disc (cx, cy, r), its outer 2 px left out.
  void ChooseDisc(int width, int height, const Eigen::Vector3d& disc, int count, int channels, int lights);
  cv::Point At(size_t s) const { return {static_cast<int>(pixels[s] % width), static_cast<int>(pixels[s] / width)}; }
  const float* Values(size_t s) const { return &values[s * lights * channels]; }
  // Copies the samples of image `light` that lie in the rows [row0, row0 + band.rows) from
  // `band` (that image's rows, original depth) through `decoder`. Thread-safe across lights.
  void GatherBand(const cv::Mat& band, int row0, int rows, int width, int light, const SampleDecoder& decoder);
  // Sets image `light`'s samples to NaN where `valid` (CV_8U rows of the image from row0, 0 =
  // invalid) is 0. Thread-safe across lights.
  void MarkInvalid(int light, const cv::Mat& valid, int row0);
  // Whether sample s has every image's value (no NaN).
  bool Complete(size_t s) const;
  // A copy whose values are linear light (space.ToLight of these fit-space values).
  SampleSet InLight(const SampleSpace& space) const;
};

// Samples that share one light matrix: the tile's (fit/lamps.h), or every sample when the
// lights are uniform. Tiles are merged until there are at most `max_groups`.
struct SampleGroup {
  std::vector<size_t> samples;
  std::vector<Eigen::Vector3d> directions;  // One per image, at the tile's centre.
};
std::vector<SampleGroup> GroupSamples(const SampleSet& samples, const FitLights& lights, double tolerance_deg,
                                      int max_groups);

// Sample s of every image divided by its irradiance (fit/lamps.h), [light][channel]; with
// `with_power` false, by its falloff only. The values are in `space`'s fit space and divided in
// linear light (a plain division when the space is proportional to light).
void CorrectedSample(const SampleSet& samples, const FitLights& lights, size_t s, bool with_power,
                     const SampleSpace& space, float* out);

// Leave-one-out error of a per-channel fit with each basis, on the sample set (closed form:
// residual / (1 - leverage)), samples divided by their irradiance. A basis needs terms +
// min_extra_lights lights to be eligible.
std::vector<BasisScore> ScoreBases(const SampleSet& samples, const FitLights& lights, const FitOptions& options);

// Residuals of `model` against the samples (divided by their irradiance) at the directions of
// each sample's tile (of `tolerance_deg`, as the fit's); sample s is at pixel model_pixels[s]
// of the model, or at samples.pixels[s] when model_pixels is null.
// The samples are in options' fit space; tiles of options.tile_tolerance_deg.
void ResidualStatistics(const Model& model, const SampleSet& samples, const FitLights& lights, const FitOptions& options,
                        FitSummary* summary, const std::vector<size_t>* model_pixels = nullptr);

}  // namespace ptm
