#include "fit/accumulate.h"

#include <algorithm>
#include <cmath>
#include <immintrin.h>

#include "model/factoring.h"

namespace ptm {
namespace {

constexpr float kBlack = 1e-6f;  // Below this a colour has no chroma (as in factoring.cpp).

// a[k * count + j] += sum_i pinv[i * terms + k] v_i[j] for every term k, over all images: in
// chunks of the row, so a chunk's samples and accumulators stay in L1 across the terms, and four
// images at a time, so an accumulator is read and written once per four products.
// With `assign`, the accumulators' old contents are ignored (no zeroing pass needed).
// Only positions [0, to) of the rows when given (to >= 0); a term's accumulators are `count`
// apart either way.
void AddProducts(const std::vector<const float*>& rows, const float* pinv, int terms, int count, float* a,
                 bool assign = false, int to = -1) {
  constexpr int kChunk = 512;
  const size_t n = rows.size();
  const int end = to < 0 ? count : to;
  for (int j0 = 0; j0 < end; j0 += kChunk) {
    const int j1 = std::min(end, j0 + kChunk);
    size_t i = 0;
    if (assign && n >= 4) {  // The first four images' products replace the old contents.
      const float* __restrict v0 = rows[0];
      const float* __restrict v1 = rows[1];
      const float* __restrict v2 = rows[2];
      const float* __restrict v3 = rows[3];
      for (int k = 0; k < terms; ++k) {
        const float p0 = pinv[k], p1 = pinv[terms + k], p2 = pinv[2 * terms + k], p3 = pinv[3 * terms + k];
        float* __restrict ak = a + static_cast<size_t>(k) * count;
        for (int j = j0; j < j1; ++j) ak[j] = p0 * v0[j] + p1 * v1[j] + p2 * v2[j] + p3 * v3[j];
      }
      i = 4;
    } else if (assign) {
      for (int k = 0; k < terms; ++k) std::fill(a + static_cast<size_t>(k) * count + j0, a + static_cast<size_t>(k) * count + j1, 0.0f);
    }
    for (; i + 4 <= n; i += 4) {
      const float* __restrict v0 = rows[i];
      const float* __restrict v1 = rows[i + 1];
      const float* __restrict v2 = rows[i + 2];
      const float* __restrict v3 = rows[i + 3];
      for (int k = 0; k < terms; ++k) {
        const float p0 = pinv[i * terms + k], p1 = pinv[(i + 1) * terms + k];
        const float p2 = pinv[(i + 2) * terms + k], p3 = pinv[(i + 3) * terms + k];
        float* __restrict ak = a + static_cast<size_t>(k) * count;
        for (int j = j0; j < j1; ++j) ak[j] += p0 * v0[j] + p1 * v1[j] + p2 * v2[j] + p3 * v3[j];
      }
    }
    for (; i < n; ++i) {
      const float* __restrict v = rows[i];
      for (int k = 0; k < terms; ++k) {
        const float p = pinv[i * terms + k];
        float* __restrict ak = a + static_cast<size_t>(k) * count;
        for (int j = j0; j < j1; ++j) ak[j] += p * v[j];
      }
    }
  }
}

// Per-image luminance (and chroma) for the malzbender and length factorings, vectorised.
void LuminanceRow(Factoring f, const float* r, const float* g, const float* b, int width, float* __restrict lum) {
  if (f == Factoring::kMalzbender) {
    for (int x = 0; x < width; ++x) lum[x] = (r[x] + g[x] + b[x]) * (1.0f / 3.0f);
  } else {
    for (int x = 0; x < width; ++x) lum[x] = std::sqrt(r[x] * r[x] + g[x] * g[x] + b[x] * b[x]);
  }
}

void AccumulateFactored(const PassSpec& spec, const std::vector<const float*>& rows, const float* pinv,
                        int row, size_t image_pixel0, Accumulators* acc) {
  const int w = acc->width, terms = acc->terms;
  float* lum_acc = spec.lum ? acc->lum.data() + static_cast<size_t>(row) * terms * w : nullptr;
  float* csum = spec.chroma ? acc->chroma_sum.data() + static_cast<size_t>(row) * 3 * w : nullptr;
  float* count = spec.chroma ? acc->chroma_count.data() + static_cast<size_t>(row) * w : nullptr;
  const bool vector_lum = spec.factoring == Factoring::kMalzbender || spec.factoring == Factoring::kLength;
  std::vector<float> lum_rows(rows.size() * static_cast<size_t>(w));
  std::vector<const float*> lum_ptrs(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    const float *r = rows[i], *g = r + w, *b = g + w;
    float* __restrict lum = lum_rows.data() + i * w;
    lum_ptrs[i] = lum;
    if (vector_lum && !spec.refit_chroma) {
      LuminanceRow(spec.factoring, r, g, b, w, lum);
      if (!csum) continue;
      for (int x = 0; x < w; ++x) {
        const bool ok = lum[x] > kBlack;
        const float inv = ok ? 1.0f / lum[x] : 0.0f;
        if (spec.chroma_average) {
          csum[x] += r[x] * inv, csum[w + x] += g[x] * inv, csum[2 * w + x] += b[x] * inv;
          count[x] += ok ? 1.0f : 0.0f;
        } else {
          csum[x] += r[x], csum[w + x] += g[x], csum[2 * w + x] += b[x];
          count[x] += 1.0f;
        }
      }
      continue;
    }
    // The plane factoring and the plane refit are piecewise: per sample.
    for (int x = 0; x < w; ++x) {
      const float c[3] = {r[x], g[x], b[x]};
      float chroma[3];
      const bool has_chroma = FactorColour(spec.factoring, c, &lum[x], chroma);
      if (spec.refit_chroma)
        lum[x] = RefitLuminance(spec.factoring, c, spec.refit_chroma + (image_pixel0 + x) * 3);
      if (!csum || (spec.chroma_average && !has_chroma)) continue;
      for (int k = 0; k < 3; ++k) csum[k * w + x] += spec.chroma_average ? chroma[k] : c[k];
      count[x] += 1.0f;
    }
  }
  if (lum_acc) AddProducts(lum_ptrs, pinv, terms, w, lum_acc);
}

}  // namespace

void Accumulators::Zero(int rows) {
  const size_t pixels = static_cast<size_t>(rows) * width;
  if (use_rgb && zero_rgb) rgb.assign(pixels * channels * terms, 0.0f);
  if (use_rgb && !zero_rgb) rgb.resize(pixels * channels * terms);
  if (use_lum) lum.assign(pixels * terms, 0.0f);
  if (use_chroma) chroma_sum.assign(pixels * 3, 0.0f), chroma_count.assign(pixels, 0.0f);
}

#if defined(__AVX2__) && defined(__FMA__)
// Products of 8-bit rows for a basis of kTerms <= 6 terms, register-blocked: 16 positions'
// accumulators for every term stay in registers while all the images go by (one pass over
// the images instead of one per four: half the loads of the chunked loop). The 1/255 of the
// samples is in `scaled_pinv` (pinv / 255, rounded once), so the bytes enter the products as
// exact integers with no division per sample; the brightest sample is kept as bytes and
// divided once, as SampleDecoder divides.
template <int kTerms>
void ProductsU8Blocked(const std::vector<const uint8_t*>& rows, const float* scaled_pinv, int count, float* a,
                       float* brightest) {
  const int n = static_cast<int>(rows.size());
  int j = 0;
  for (; j + 16 <= count; j += 16) {
    __m256 lo[kTerms], hi[kTerms];
    for (int k = 0; k < kTerms; ++k) lo[k] = hi[k] = _mm256_setzero_ps();
    __m128i top = _mm_setzero_si128();
    for (int i = 0; i < n; ++i) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[i] + j));
      top = _mm_max_epu8(top, bytes);
      const __m256 v_lo = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
      const __m256 v_hi = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(bytes, 8)));
      const float* p = scaled_pinv + static_cast<size_t>(i) * kTerms;
      for (int k = 0; k < kTerms; ++k) {
        const __m256 pk = _mm256_broadcast_ss(p + k);
        lo[k] = _mm256_fmadd_ps(pk, v_lo, lo[k]);
        hi[k] = _mm256_fmadd_ps(pk, v_hi, hi[k]);
      }
    }
    for (int k = 0; k < kTerms; ++k) {
      _mm256_storeu_ps(a + static_cast<size_t>(k) * count + j, lo[k]);
      _mm256_storeu_ps(a + static_cast<size_t>(k) * count + j + 8, hi[k]);
    }
    if (brightest) {
      const __m256 full_scale = _mm256_set1_ps(255.0f);
      const __m256 top_lo = _mm256_div_ps(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(top)), full_scale);
      const __m256 top_hi = _mm256_div_ps(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(top, 8))), full_scale);
      _mm256_storeu_ps(brightest + j, _mm256_max_ps(top_lo, _mm256_loadu_ps(brightest + j)));
      _mm256_storeu_ps(brightest + j + 8, _mm256_max_ps(top_hi, _mm256_loadu_ps(brightest + j + 8)));
    }
  }
  for (; j < count; ++j) {  // The same operations, one position at a time.
    float sum[kTerms] = {};
    uint8_t top = 0;
    for (int i = 0; i < n; ++i) {
      top = std::max(top, rows[i][j]);
      const float v = rows[i][j];
      for (int k = 0; k < kTerms; ++k) sum[k] = std::fma(scaled_pinv[static_cast<size_t>(i) * kTerms + k], v, sum[k]);
    }
    for (int k = 0; k < kTerms; ++k) a[static_cast<size_t>(k) * count + j] = sum[k];
    if (brightest) brightest[j] = std::max(static_cast<float>(top) / 255.0f, brightest[j]);
  }
}
#endif

void AccumulateRowU8(const std::vector<const uint8_t*>& rows, const float* pinv, int row, float* brightest,
                     Accumulators* acc) {
  constexpr int kChunk = 512;  // As AddProducts: a chunk's samples stay in L1 across the terms.
  const int terms = acc->terms, count = acc->width * acc->channels, n = static_cast<int>(rows.size());
  float* a = acc->rgb.data() + static_cast<size_t>(row) * terms * count;
#if defined(__AVX2__) && defined(__FMA__)
  if (terms == 6 || terms == 4) {  // PTM, HSH-4.
    thread_local std::vector<float> scaled;
    scaled.resize(static_cast<size_t>(n) * terms);
    for (size_t e = 0; e < scaled.size(); ++e) scaled[e] = static_cast<float>(static_cast<double>(pinv[e]) / 255.0);
    if (terms == 6) return ProductsU8Blocked<6>(rows, scaled.data(), count, a, brightest);
    return ProductsU8Blocked<4>(rows, scaled.data(), count, a, brightest);
  }
#endif
  std::vector<const float*> chunk_rows(n);
  thread_local std::vector<float> samples;
  samples.resize(static_cast<size_t>(n) * kChunk);
  for (int j0 = 0; j0 < count; j0 += kChunk) {
    const int len = std::min(kChunk, count - j0);
    for (int i = 0; i < n; ++i) {
      const uint8_t* __restrict p = rows[i] + j0;
      float* __restrict v = samples.data() + static_cast<size_t>(i) * kChunk;
      for (int j = 0; j < len; ++j) v[j] = static_cast<float>(p[j]) / 255.0f;
      if (brightest) BrightestOf(v, len, brightest + j0);
      chunk_rows[i] = v;
    }
    // Positions 0 .. len of the chunk are j0 .. j0 + len of the row; a term's accumulators
    // are still `count` apart.
    AddProducts(chunk_rows, pinv, terms, count, a + j0, /*assign=*/true, len);
  }
}

void AccumulateRow(const PassSpec& spec, const std::vector<const float*>& rows, const float* pinv, int row,
                   size_t image_pixel0, Accumulators* acc) {
  const int w = acc->width, terms = acc->terms, cn = acc->channels;
  if (spec.rgb) {
    float* a = acc->rgb.data() + static_cast<size_t>(row) * cn * terms * w;
    if (spec.interleaved) {
      AddProducts(rows, pinv, terms, w * cn, a, /*assign=*/true);
    } else {
      std::vector<const float*> planes(rows.size());
      for (int c = 0; c < cn; ++c) {
        for (size_t i = 0; i < rows.size(); ++i) planes[i] = rows[i] + static_cast<size_t>(c) * w;
        AddProducts(planes, pinv, terms, w, a + static_cast<size_t>(c) * terms * w);
      }
    }
  }
  if (spec.lum || spec.chroma) AccumulateFactored(spec, rows, pinv, row, image_pixel0, acc);
}

void CensorClippedRow(const SampleRows& rows, const float* brightest_row, const float* design, const float* pinv,
                      float clip_level, int iterations, int row, bool interleaved, Accumulators* acc,
                      const std::vector<const float*>* level_scale) {
  const int terms = acc->terms, n = static_cast<int>(rows.size());
  float* a_row = acc->rgb.data() + static_cast<size_t>(row) * acc->channels * terms * acc->width;
  // Interleaved rows are one plane of width x channels independent values.
  const int cn = interleaved ? 1 : acc->channels, w = interleaved ? acc->width * acc->channels : acc->width;
  std::vector<int> clipped;
  std::vector<float> target;
  constexpr int kBlock = 32;  // Most pixels have no clipped sample: skip blocks without one.
  const int per_pixel = interleaved ? acc->channels : 1;  // Positions per pixel of a plane.
  std::vector<float> level;
  for (int c = 0; c < cn; ++c) {
    float* a_plane = a_row + static_cast<size_t>(c) * terms * w;
    const float* brightest = brightest_row + static_cast<size_t>(c) * w;
    for (int x = 0; x < w; ++x) {
      if (x % kBlock == 0 && x + kBlock <= w) {
        int any = 0;
        for (int t = 0; t < kBlock; ++t) any |= brightest[x + t] >= clip_level;
        if (!any) {
          x += kBlock - 1;
          continue;
        }
      }
      if (brightest[x] < clip_level) continue;
      clipped.clear();
      level.clear();
      for (int i = 0; i < n; ++i) {
        // Scaled samples clip at the scaled level: the same product, so the test is exact.
        const float at = level_scale ? clip_level * (*level_scale)[i][x / per_pixel] : clip_level;
        if (rows(i, static_cast<size_t>(c) * w + x) >= at) clipped.push_back(i), level.push_back(at);
      }
      if (clipped.empty() || static_cast<int>(clipped.size()) == n) continue;
      float a[kMaxTerms];
      for (int k = 0; k < terms; ++k) a[k] = a_plane[static_cast<size_t>(k) * w + x];
      target.resize(clipped.size());  // The values the current fit used.
      for (size_t j = 0; j < clipped.size(); ++j) target[j] = rows(clipped[j], static_cast<size_t>(c) * w + x);
      for (int it = 0; it < iterations; ++it) {
        for (size_t j = 0; j < clipped.size(); ++j) {
          const int i = clipped[j];
          float predicted = 0;
          for (int k = 0; k < terms; ++k) predicted += design[i * terms + k] * a[k];
          const float next = std::max(level[j], predicted);
          const float change = next - target[j];
          target[j] = next;
          for (int k = 0; k < terms; ++k) a[k] += pinv[i * terms + k] * change;
        }
      }
      for (int k = 0; k < terms; ++k) a_plane[static_cast<size_t>(k) * w + x] = a[k];
    }
  }
}

void ScatterSegment(const Accumulators& seg, int x0, int row, Accumulators* band) {
  const int sw = seg.width, w = band->width, terms = band->terms, cn = band->channels;
  // Copies `planes` planes of `per` values per pixel from seg's row 0 to band's row `row`.
  auto scatter = [&](const std::vector<float>& from, std::vector<float>* to, int planes, int per) {
    const float* src = from.data();
    float* dst = to->data() + static_cast<size_t>(row) * planes * w * per;
    for (int p = 0; p < planes; ++p)
      std::copy_n(src + static_cast<size_t>(p) * sw * per, sw * per, dst + (static_cast<size_t>(p) * w + x0) * per);
  };
  if (seg.use_rgb) {
    if (!seg.zero_rgb) scatter(seg.rgb, &band->rgb, terms, cn);  // Interleaved: [term][x * cn + j].
    else scatter(seg.rgb, &band->rgb, cn * terms, 1);            // Planar: [c * terms + term][x].
  }
  if (seg.use_lum) scatter(seg.lum, &band->lum, terms, 1);
  if (seg.use_chroma) {
    scatter(seg.chroma_sum, &band->chroma_sum, 3, 1);
    scatter(seg.chroma_count, &band->chroma_count, 1, 1);
  }
}

void InterleavedToPixelLayout(const float* a, int channels, int terms, int width, float* out) {
  const size_t count = static_cast<size_t>(width) * channels;
  for (int x = 0; x < width; ++x)
    for (int c = 0; c < channels; ++c) {
      const size_t j = static_cast<size_t>(x) * channels + (channels == 3 ? 2 - c : c);  // BGR in memory.
      float* dst = out + (static_cast<size_t>(x) * channels + c) * terms;
      for (int k = 0; k < terms; ++k) dst[k] = a[k * count + j];
    }
}

void ToPixelLayout(const float* planar, int planes, int width, float* out) {
  for (int x = 0; x < width; ++x)
    for (int p = 0; p < planes; ++p) out[static_cast<size_t>(x) * planes + p] = planar[static_cast<size_t>(p) * width + x];
}

}  // namespace ptm
