// Floats to IEEE halves and back (round to nearest even), eight at a time with F16C: the
// scratch storage of the streaming 8-bit sinks (model/ptm_sink.h, model/rti_sink.h), whose
// files quantise to 8 bits, far coarser than a half's 11 significant bits.
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace ptm::internal {

inline constexpr float kHalfMax = 65504.0f;  // Beyond it a half is infinite.

#if defined(__F16C__)
inline void ToHalves(const float* in, size_t n, uint16_t* out) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; ++i) out[i] = _cvtss_sh(in[i], _MM_FROUND_TO_NEAREST_INT);
}
inline void FromHalves(const uint16_t* in, size_t n, float* out) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
  for (; i < n; ++i) out[i] = _cvtsh_ss(in[i]);
}
#else
#error "model/halves.h needs F16C (-mf16c, on by default in the top-level CMakeLists)"
#endif

}  // namespace ptm::internal
