#include "model/model.h"

#include "capture/base/error.h"

namespace ptm {

std::string FactoringName(Factoring f) {
  switch (f) {
    case Factoring::kRgb: return "rgb";
    case Factoring::kMalzbender: return "malzbender";
    case Factoring::kLength: return "length";
    case Factoring::kPlane: return "plane";
  }
  return "?";
}

bool ParseFactoring(const std::string& name, Factoring* f) {
  for (Factoring v : {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane})
    if (FactoringName(v) == name) return *f = v, true;
  return false;
}

void Model::Allocate() {
  // Fresh buffers: zeros from the allocator, no write pass (model/large_buffer.h).
  coeffs = FloatBuffer(Pixels() * FloatsPerPixel());
  chroma = factoring == Factoring::kRgb ? FloatBuffer() : FloatBuffer(Pixels() * 3);
  coverage = has_coverage ? FloatBuffer(Pixels()) : FloatBuffer();
}

void Model::Validate(const std::string& source) const {
  if (width <= 0 || height <= 0) throw InputError(source, "model has no pixels");
  if (channels != 1 && channels != 3) throw InputError(source, "model must have 1 or 3 channels");
  if (factoring != Factoring::kRgb && channels != 3)
    throw InputError(source, "a factored model must have 3 channels");
  if (coeffs.size() != Pixels() * FloatsPerPixel())
    throw InputError(source, "coefficient count does not match the model size");
  if (chroma.size() != (factoring == Factoring::kRgb ? 0 : Pixels() * 3))
    throw InputError(source, "chroma size does not match the model size");
  if (coverage.size() != (has_coverage ? Pixels() : 0))
    throw InputError(source, "coverage size does not match the model size");
  if (!(value_max > 0)) throw InputError(source, "value_max must be positive");
  if (learned) {
    if (factoring != Factoring::kRgb || channels != 3)
      throw InputError(source, "a learned model must be rgb with 3 channels");
    learned->Validate(source);
  }
}

void EvalLightWeights(const Model& model, const Eigen::Vector3d& light, float* w) {
  if (model.learned) return model.learned->LightWeights(light, w);
  EvalBasis(model.basis, light, w);
}

void EvalPixel(const Model& model, size_t pixel, const float* w, float* rgb) {
  const int terms = model.Terms();
  const float* a = model.coeffs.data() + pixel * model.FloatsPerPixel();
  if (model.learned) {  // I_c = w_c0 + sum_k w_ck c_k.
    for (int c = 0; c < 3; ++c) {
      const float* wc = w + c * (terms + 1);
      float s = wc[0];
      for (int k = 0; k < terms; ++k) s += wc[k + 1] * a[k];
      rgb[c] = s;
    }
    return;
  }
  auto dot = [&](const float* c) {
    float s = 0;
    for (int k = 0; k < terms; ++k) s += c[k] * w[k];
    return s;
  };
  if (model.factoring == Factoring::kRgb) {
    for (int c = 0; c < model.channels; ++c) rgb[c] = dot(a + c * terms);
    return;
  }
  const float* chroma = model.chroma.data() + pixel * 3;
  const float l = dot(a);
  if (model.factoring == Factoring::kPlane) {
    for (int c = 0; c < 3; ++c) rgb[c] = chroma[c] + l * (l < 0 ? chroma[c] : 1.0f - chroma[c]);
  } else {
    for (int c = 0; c < 3; ++c) rgb[c] = chroma[c] * l;
  }
}

}  // namespace ptm
