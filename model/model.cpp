#include "model/model.h"

#include <immintrin.h>

#include <algorithm>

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

namespace {

#if defined(__AVX2__) && defined(__FMA__)
// kChunks = ceil(K / 8) vectors of coefficients per pixel; the last is a masked load, so no
// read goes past the model's last coefficient.
template <int kChunks>
void LearnedPixelsAvx(const float* a, int planes, int count, const float* w, float* rgb) {
  const int k1 = planes + 1;
  alignas(32) float padded[3][kChunks * 8] = {};
  for (int c = 0; c < 3; ++c) std::copy_n(w + c * k1 + 1, planes, padded[c]);
  __m256 wv[3][kChunks];
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < kChunks; ++j) wv[c][j] = _mm256_load_ps(padded[c] + 8 * j);
  const int tail = planes - 8 * (kChunks - 1);  // 1..8 coefficients in the last chunk.
  alignas(32) int32_t mask_bits[8];
  for (int i = 0; i < 8; ++i) mask_bits[i] = i < tail ? -1 : 0;
  const __m256i tail_mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(mask_bits));
  const __m128 bias = _mm_setr_ps(w[0], w[k1], w[2 * k1], 0.0f);
  const __m256 zero = _mm256_setzero_ps();
  for (int x = 0; x < count; ++x) {
    const float* p = a + static_cast<size_t>(x) * planes;
    __m256 acc0 = zero, acc1 = zero, acc2 = zero;
    for (int j = 0; j < kChunks; ++j) {
      const __m256 v = j + 1 < kChunks ? _mm256_loadu_ps(p + 8 * j) : _mm256_maskload_ps(p + 8 * j, tail_mask);
      acc0 = _mm256_fmadd_ps(v, wv[0][j], acc0);
      acc1 = _mm256_fmadd_ps(v, wv[1][j], acc1);
      acc2 = _mm256_fmadd_ps(v, wv[2][j], acc2);
    }
    // Horizontal sums of the three accumulators into lanes 0, 1, 2.
    const __m256 h = _mm256_hadd_ps(_mm256_hadd_ps(acc0, acc1), _mm256_hadd_ps(acc2, zero));
    const __m128 s = _mm_add_ps(_mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1)), bias);
    float* out = rgb + 3 * static_cast<size_t>(x);
    if (x + 1 < count) {
      _mm_storeu_ps(out, s);  // Its 4th lane is overwritten by the next pixel's red.
    } else {
      _mm_storel_pi(reinterpret_cast<__m64*>(out), s);
      _mm_store_ss(out + 2, _mm_movehl_ps(s, s));
    }
  }
}

template <int kChunks>
bool DispatchLearned(int chunks, const float* a, int planes, int count, const float* w, float* rgb) {
  if constexpr (kChunks > (kMaxLearnedPlanes + 7) / 8) {
    return false;
  } else {
    if (chunks != kChunks) return DispatchLearned<kChunks + 1>(chunks, a, planes, count, w, rgb);
    LearnedPixelsAvx<kChunks>(a, planes, count, w, rgb);
    return true;
  }
}
#endif

}  // namespace

void EvalLearnedPixels(const Model& model, size_t first, int count, const float* w, float* rgb) {
  const int planes = model.Terms();
  const float* a = model.coeffs.data() + first * planes;
#if defined(__AVX2__) && defined(__FMA__)
  if (DispatchLearned<1>((planes + 7) / 8, a, planes, count, w, rgb)) return;
#endif
  for (int x = 0; x < count; ++x) EvalPixel(model, first + x, w, rgb + 3 * static_cast<size_t>(x));
}

}  // namespace ptm
