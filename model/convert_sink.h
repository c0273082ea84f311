// Converting a factored (plane) fit, or one in linear light, to a per-channel one of the same
// basis in display values as it is fitted:
// the least-squares rgb model of its own reconstruction at the capture lights, pixel by pixel
// (what ConvertToRgb does for a whole model, fit/evaluate.h). RgbConvertingSink lets a
// plane-factored fit stream to a .ptm or .rti sink, which hold per-channel models only.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <memory>
#include <vector>

#include "model/fit_sink.h"

namespace ptm {

// The conversion for models of one shape and one set of lights.
class RgbConversion {
 public:
  RgbConversion(const Model& shape, Basis basis, const std::vector<Eigen::Vector3d>& lights);
  // The rgb model's shape (3 channels, rgb factoring, `basis`).
  const Model& rgb_shape() const { return rgb_; }
  // One row of `width` pixels: `coeffs` and `chroma` in the source's Model layout, `out` in the
  // rgb model's (width x 3 x terms, overwritten); pixels whose `coverage` is 0 (when given)
  // get zero coefficients. Thread-safe.
  void ConvertRow(const float* coeffs, const float* chroma, float* out,
                  const float* coverage = nullptr) const;
  size_t source_floats_per_pixel() const { return source_.FloatsPerPixel(); }
  // RMS difference (normalised display values, clamped as shown) between the converted model
  // and the source at the lights, over every row converted so far: what the conversion costs.
  double ResidualRms() const;

 private:
  Model source_, rgb_;
  int lights_ = 0;
  // [light][kMaxTerms] source weights, [light][term] the rgb basis' pseudo-inverse and design.
  std::vector<float> weights_, pinv_, design_;
  mutable std::atomic<double> residual_sum_{0};
  mutable std::atomic<long> residual_count_{0};
};

// Forwards a factored fit to `inner` as the rgb model RgbConversion gives, row by row.
class RgbConvertingSink : public FitSink {
 public:
  RgbConvertingSink(FitSink* inner, std::vector<Eigen::Vector3d> lights) : inner_(inner), lights_(std::move(lights)) {}
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int row0, int rows) override;
  float* Coverage(int row0, int rows) override { return coverage_ = inner_->Coverage(row0, rows); }
  void CommitRow(int row0, int r) override;
  void Commit(int row0, int rows) override { inner_->Commit(row0, rows); }

 private:
  FitSink* inner_;
  std::vector<Eigen::Vector3d> lights_;
  std::unique_ptr<RgbConversion> conversion_;
  std::vector<float> coeffs_, chroma_;  // The band, in the factored model's layout.
  float* inner_coeffs_ = nullptr;
  float* coverage_ = nullptr;  // The band's, when the model records coverage.

 public:
  const RgbConversion* conversion() const { return conversion_.get(); }
};

}  // namespace ptm
