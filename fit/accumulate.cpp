#include "fit/accumulate.h"

#include "fit/factoring.h"

namespace ptm {
namespace {

// T is the number of terms, known at compile time for the bases we have so the innermost
// loops unroll and vectorise; 0 means "use `terms`".
template <int T>
void AccumulateRgb(const std::vector<const float*>& rows, const float* pinv, int width, int cn,
                   int terms, float* acc) {
  const int t = T > 0 ? T : terms;
  const size_t batch = rows.size();
  for (int x = 0; x < width; ++x) {
    float* a = acc + static_cast<size_t>(x) * cn * t;
    for (size_t b = 0; b < batch; ++b) {
      const float* v = rows[b] + x * cn;
      const float* p = pinv + b * t;
      for (int c = 0; c < cn; ++c) {
        const float s = v[c];
        for (int k = 0; k < t; ++k) a[c * t + k] += p[k] * s;
      }
    }
  }
}

template <int T>
void Dispatch(const std::vector<const float*>& rows, const float* pinv, int width, int cn, int terms,
              float* acc) {
  AccumulateRgb<T>(rows, pinv, width, cn, terms, acc);
}

void AccumulateFactored(const PassSpec& spec, const std::vector<const float*>& rows,
                        const float* pinv, int width, int terms, size_t pixel0, Accumulators* acc) {
  const size_t batch = rows.size();
  for (int x = 0; x < width; ++x) {
    const size_t pixel = pixel0 + x;
    float* lum_acc = spec.lum ? acc->lum.data() + pixel * terms : nullptr;
    float* csum = spec.chroma ? acc->chroma_sum.data() + pixel * 3 : nullptr;
    const float* fixed = spec.refit_chroma ? spec.refit_chroma->data() + pixel * 3 : nullptr;
    for (size_t b = 0; b < batch; ++b) {
      const float* v = rows[b] + x * 3;
      float lum, chroma[3];
      bool has_chroma = FactorColour(spec.factoring, v, &lum, chroma);
      if (fixed) lum = RefitLuminance(spec.factoring, v, fixed);
      if (lum_acc) {
        const float* p = pinv + b * terms;
        for (int k = 0; k < terms; ++k) lum_acc[k] += p[k] * lum;
      }
      if (!csum) continue;
      if (spec.chroma_average) {
        if (!has_chroma) continue;
        for (int c = 0; c < 3; ++c) csum[c] += chroma[c];
      } else {
        for (int c = 0; c < 3; ++c) csum[c] += v[c];
      }
      acc->chroma_count[pixel] += 1;
    }
  }
}

}  // namespace

void AccumulateRow(const PassSpec& spec, const std::vector<const float*>& rows, const float* pinv,
                   int width, size_t pixel0, Accumulators* acc) {
  const int terms = acc->terms, cn = acc->channels;
  if (spec.rgb) {
    float* a = acc->rgb.data() + pixel0 * cn * terms;
    switch (terms) {
      case 4: Dispatch<4>(rows, pinv, width, cn, terms, a); break;
      case 6: Dispatch<6>(rows, pinv, width, cn, terms, a); break;
      case 9: Dispatch<9>(rows, pinv, width, cn, terms, a); break;
      case 16: Dispatch<16>(rows, pinv, width, cn, terms, a); break;
      default: Dispatch<0>(rows, pinv, width, cn, terms, a); break;
    }
  }
  if (spec.lum || spec.chroma) AccumulateFactored(spec, rows, pinv, width, terms, pixel0, acc);
}

}  // namespace ptm
