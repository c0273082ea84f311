// Quantising PTM coefficient planes to bytes (formats.md): the per-coefficient scale and bias
// a PTM_1.2 header carries, chosen from each coefficient's range, and the byte of each value.
// Shared by the Model writer (ptm_writer.cpp) and the fit's streaming sink (ptm_sink.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <immintrin.h>
#include <limits>
#include <string>

#include "model/model.h"
#include "model/ptm_format.h"

namespace ptm::internal {

inline constexpr double kMaxPtmScale = 1e6;  // The reader's bound (ptm_reader.cpp).

// One coefficient's quantiser: a = (byte - bias) * scale, byte 0..255, a in output units.
struct Quantiser {
  std::string scale_text;  // As written; `scale` is parsed back from it, as a reader would.
  double scale = 1.0;
  int bias = 0;
};

// Range of one coefficient (output units) over a plane, widened to include 0.
struct Range {
  float lo = 0, hi = 0;
};

// The smallest written scale for which some integer bias 0..255 maps [lo, hi] (lo <= 0 <= hi)
// into bytes 0..255, and the smallest such bias (ptm_quantise.cpp says why it is a fixed point).
Quantiser ChooseQuantiser(double lo, double hi);

// The six quantisers of `range`; throws InputError naming `target` when a coefficient spans
// more than a PTM holds (scale above kMaxPtmScale).
std::array<Quantiser, 6> ChooseQuantisers(const std::array<Range, 6>& range, const std::string& target);

// "PTM_1.2\nPTM_FORMAT_RGB\nW\nH\nscales\nbiases\n".
std::string PtmHeaderText(int width, int height, PtmFormat format, const std::array<Quantiser, 6>& q);

// Throws InputError naming `target` unless `shape` can be stored as `format`: the PTM basis;
// LRGB needs the malzbender or length factoring, RGB the rgb factoring with 3 channels; not
// linear light.
void CheckPtmShape(const Model& shape, PtmFormat format, const std::string& target);

// LRGB stores chroma as bytes, so chroma above 1 (a saturated colour under the malzbender
// factoring, whose chroma is C / mean(C)) would clip. The product chroma * L is what is
// rendered, so each pixel's chroma is divided by its largest component and its luminance
// coefficients multiplied by it: exact, and it uses the whole byte range for chroma.
inline float LrgbChromaScale(const float* chroma) {
  const float top = std::max({chroma[0], chroma[1], chroma[2]});
  return top > 1e-6f ? top : 1.0f;
}

// Rounds to a byte 0..255 (NaN to 0).
inline uint8_t ToByte(double x) {
  if (!(x > 0)) return 0;
  return static_cast<uint8_t>(std::min(std::nearbyint(x), 255.0));
}

// Bytes of a file row: the quantiser's, except that a plane's extreme values take the end bytes
// (less than 1.004 steps from their exact positions, since ChooseQuantiser leaves under one
// step of slack at either end), so the range of the file's own values is the quantiser's. The
// constants repeat every 6 values; laid out over 24 (a multiple of 6 and of the 8-float vector)
// the loop below is branch-free and vectorises.
class RowQuantiser {
 public:
  RowQuantiser(const std::array<Quantiser, 6>& q, const std::array<Range, 6>& range) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    for (int t = 0; t < kPeriod; ++t) {
      const int k = t % 6;
      inv_scale_[t] = static_cast<float>(1.0 / q[k].scale);
      bias_[t] = static_cast<float>(q[k].bias);
      lo_[t] = range[k].lo < 0 ? range[k].lo : -kInf;
      hi_[t] = range[k].hi > 0 ? range[k].hi : kInf;
    }
  }
  // values: count output-unit values of consecutive pixels, 6 per pixel.
  void Quantise(const float* values, size_t count, uint8_t* out) const {
    size_t j0 = 0;
#if defined(__AVX2__) && defined(__FMA__)
    // The same operations as One, eight lanes at a time (GCC leaves One's loop mostly scalar).
    for (; j0 + kPeriod <= count; j0 += kPeriod) {
      __m256i q[4];
      for (int v = 0; v < 3; ++v) {
        const __m256 x = _mm256_loadu_ps(values + j0 + 8 * v);
        __m256 b = _mm256_round_ps(_mm256_fmadd_ps(x, _mm256_loadu_ps(inv_scale_ + 8 * v), _mm256_loadu_ps(bias_ + 8 * v)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
        b = _mm256_min_ps(_mm256_max_ps(b, _mm256_setzero_ps()), _mm256_set1_ps(255.0f));
        b = _mm256_blendv_ps(b, _mm256_setzero_ps(), _mm256_cmp_ps(x, _mm256_loadu_ps(lo_ + 8 * v), _CMP_LE_OQ));
        b = _mm256_blendv_ps(b, _mm256_set1_ps(255.0f), _mm256_cmp_ps(x, _mm256_loadu_ps(hi_ + 8 * v), _CMP_GE_OQ));
        q[v] = _mm256_cvttps_epi32(b);
      }
      q[3] = _mm256_setzero_si256();
      // packs/packus interleave 128-bit lanes; the permutation puts the 32 bytes back in order.
      const __m256i bytes = _mm256_permutevar8x32_epi32(
          _mm256_packus_epi16(_mm256_packs_epi32(q[0], q[1]), _mm256_packs_epi32(q[2], q[3])),
          _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
      alignas(32) uint8_t tmp[32];
      _mm256_store_si256(reinterpret_cast<__m256i*>(tmp), bytes);
      std::memcpy(out + j0, tmp, kPeriod);
    }
#else
    for (; j0 + kPeriod <= count; j0 += kPeriod)
      for (int t = 0; t < kPeriod; ++t) out[j0 + t] = One(values[j0 + t], t);
#endif
    for (size_t j = j0; j < count; ++j) out[j] = One(values[j], static_cast<int>(j - j0));
  }

 private:
  static constexpr int kPeriod = 24;
  uint8_t One(float v, int t) const {
    float b = std::min(std::max(std::nearbyint(v * inv_scale_[t] + bias_[t]), 0.0f), 255.0f);
    b = v <= lo_[t] ? 0.0f : b;
    b = v >= hi_[t] ? 255.0f : b;
    return static_cast<uint8_t>(static_cast<int>(b));
  }
  float inv_scale_[kPeriod], bias_[kPeriod], lo_[kPeriod], hi_[kPeriod];
};

}  // namespace ptm::internal
