#include "model/convert_sink.h"

#include <algorithm>
#include <cmath>

#include "model/light_solve.h"

namespace ptm {

namespace {
Model ShapeOf(const Model& m) {  // Without the coefficients.
  Model shape;
  shape.width = m.width, shape.height = m.height;
  shape.basis = m.basis, shape.factoring = m.factoring, shape.channels = m.channels;
  shape.value_max = m.value_max, shape.linear_light = m.linear_light, shape.light_frame = m.light_frame;
  shape.encoding = m.encoding;
  shape.has_coverage = m.has_coverage;
  return shape;
}
}  // namespace

RgbConversion::RgbConversion(const Model& shape, Basis basis, const std::vector<Eigen::Vector3d>& lights)
    : source_(ShapeOf(shape)), rgb_(ShapeOf(shape)), lights_(static_cast<int>(lights.size())) {
  rgb_.basis = basis;
  rgb_.factoring = Factoring::kRgb;
  rgb_.channels = 3;
  rgb_.linear_light = false;  // Display values: a linear source is encoded before the fit.
  const LightSolve solve = SolveLights(basis, lights, LightSolveOptions{});
  const int terms = BasisTerms(basis);
  weights_.resize(static_cast<size_t>(lights_) * kMaxTerms), pinv_.resize(static_cast<size_t>(lights_) * terms);
  design_.resize(static_cast<size_t>(lights_) * terms);
  for (int i = 0; i < lights_; ++i) {
    EvalBasis(source_.basis, lights[i], weights_.data() + i * kMaxTerms);
    for (int t = 0; t < terms; ++t) {
      pinv_[i * terms + t] = static_cast<float>(solve.pinv(t, i));
      design_[i * terms + t] = static_cast<float>(solve.design(i, t));
    }
  }
}

double RgbConversion::ResidualRms() const {
  const long n = residual_count_.load();
  return n ? std::sqrt(residual_sum_.load() / n) : 0;
}

void RgbConversion::ConvertRow(const float* coeffs, const float* chroma, float* out,
                               const float* coverage) const {
  // EvalPixel reads a Model: the row is copied into a one-row model of this thread's.
  thread_local Model row;
  const int w = source_.width, terms = rgb_.Terms();
  if (row.width != w || row.basis != source_.basis || row.factoring != source_.factoring) {
    row = source_;
    row.height = 1;
    row.Allocate();
  }
  std::copy_n(coeffs, row.coeffs.size(), row.coeffs.data());
  if (!row.chroma.empty()) std::copy_n(chroma, row.chroma.size(), row.chroma.data());
  std::fill_n(out, static_cast<size_t>(w) * 3 * terms, 0.0f);
  thread_local std::vector<float> values;  // The source's display values at each light.
  values.resize(static_cast<size_t>(lights_) * 3);
  double sum = 0;
  long count = 0;
  for (int c = 0; c < w; ++c) {
    float* a = out + static_cast<size_t>(c) * 3 * terms;
    if (coverage && coverage[c] <= 0) continue;  // An empty pixel: zero coefficients.
    for (int i = 0; i < lights_; ++i) {
      float* rgb = &values[i * 3];
      EvalPixel(row, c, weights_.data() + i * kMaxTerms, rgb);
      if (source_.linear_light)
        for (int ch = 0; ch < 3; ++ch) rgb[ch] = source_.encoding.ToCode(std::max(0.0f, rgb[ch]));
      for (int ch = 0; ch < 3; ++ch)
        for (int t = 0; t < terms; ++t) a[ch * terms + t] += pinv_[i * terms + t] * rgb[ch];
    }
    for (int i = 0; i < lights_; ++i)
      for (int ch = 0; ch < 3; ++ch) {
        float fitted = 0;
        for (int t = 0; t < terms; ++t) fitted += design_[i * terms + t] * a[ch * terms + t];
        const double e =
            std::clamp(fitted, 0.0f, 1.0f) - std::clamp(values[i * 3 + ch], 0.0f, 1.0f);
        sum += e * e, ++count;
      }
  }
  residual_sum_ += sum;
  residual_count_ += count;
}

void RgbConvertingSink::Begin(const Model& shape) {
  conversion_ = std::make_unique<RgbConversion>(shape, shape.basis, lights_);
  inner_->Begin(conversion_->rgb_shape());
}

float* RgbConvertingSink::Coeffs(int row0, int rows) {
  const Model& rgb = conversion_->rgb_shape();
  inner_coeffs_ = inner_->Coeffs(row0, rows);
  coeffs_.resize(static_cast<size_t>(rows) * rgb.width * conversion_->source_floats_per_pixel());
  return coeffs_.data();
}

float* RgbConvertingSink::Chroma(int, int rows) {
  chroma_.resize(static_cast<size_t>(rows) * conversion_->rgb_shape().width * 3);
  return chroma_.data();
}

void RgbConvertingSink::CommitRow(int row0, int r) {
  const Model& rgb = conversion_->rgb_shape();
  const size_t w = rgb.width;
  conversion_->ConvertRow(coeffs_.data() + r * w * conversion_->source_floats_per_pixel(),
                          chroma_.data() + r * w * 3, inner_coeffs_ + r * w * rgb.FloatsPerPixel(),
                          coverage_ ? coverage_ + r * w : nullptr);
  inner_->CommitRow(row0, r);
}

}  // namespace ptm
