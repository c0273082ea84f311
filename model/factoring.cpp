#include "model/factoring.h"

#include <algorithm>
#include <cmath>

namespace ptm {
namespace {
constexpr float kEpsilon = 1e-6f;  // Below this a colour is black: its chroma is undefined.
constexpr float kPlaneSum = 1.5f;  // r + g + b on the mid-grey plane.

float Dot(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

bool FactorColour(Factoring f, const float* c, float* lum, float* chroma) {
  const float s = c[0] + c[1] + c[2];
  switch (f) {
    case Factoring::kRgb:
      *lum = s / 3;
      return false;
    case Factoring::kMalzbender:
    case Factoring::kLength: {
      const float l = f == Factoring::kMalzbender ? s / 3 : std::sqrt(Dot(c, c));
      *lum = l;
      if (!(l > kEpsilon)) return false;
      for (int k = 0; k < 3; ++k) chroma[k] = c[k] / l;
      return true;
    }
    case Factoring::kPlane: {
      if (s <= kPlaneSum) {  // Dark side: along the ray from black.
        *lum = s / kPlaneSum - 1;
        if (!(s > kEpsilon)) return false;
        for (int k = 0; k < 3; ++k) chroma[k] = c[k] * (kPlaneSum / s);
        return true;
      }
      *lum = (s - kPlaneSum) / kPlaneSum;  // Light side: along the ray from white.
      if (!(3 - s > kEpsilon)) return false;
      const float u = kPlaneSum / (3 - s);
      for (int k = 0; k < 3; ++k) chroma[k] = 1 + (c[k] - 1) * u;
      return true;
    }
  }
  return false;
}

float RefitLuminance(Factoring f, const float* c, const float* chroma) {
  if (f == Factoring::kMalzbender || f == Factoring::kLength) {
    const float n2 = Dot(chroma, chroma);
    return n2 > kEpsilon ? Dot(c, chroma) / n2 : 0.0f;
  }
  if (f == Factoring::kPlane) {
    // Dark branch: C ~ (1 + l) P with l <= 0. Light branch: C - P ~ l (1 - P) with l >= 0.
    const float* p = chroma;
    const float n2 = Dot(p, p);
    const float dark = std::clamp(n2 > kEpsilon ? Dot(c, p) / n2 - 1 : -1.0f, -1.0f, 0.0f);
    const float w[3] = {1 - p[0], 1 - p[1], 1 - p[2]};
    const float d[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
    const float w2 = Dot(w, w);
    const float light = std::max(w2 > kEpsilon ? Dot(d, w) / w2 : 0.0f, 0.0f);
    float err_dark = 0, err_light = 0;
    for (int k = 0; k < 3; ++k) {
      const float ed = c[k] - (1 + dark) * p[k], el = d[k] - light * w[k];
      err_dark += ed * ed, err_light += el * el;
    }
    return err_dark <= err_light ? dark : light;
  }
  return (c[0] + c[1] + c[2]) / 3;
}

void ReconstructColour(Factoring f, const float* chroma, float lum, float* rgb) {
  for (int k = 0; k < 3; ++k) {
    if (f == Factoring::kPlane) rgb[k] = chroma[k] + lum * (lum < 0 ? chroma[k] : 1 - chroma[k]);
    else rgb[k] = chroma[k] * lum;
  }
}

void DefaultChroma(Factoring f, float* chroma) {
  const float v = f == Factoring::kLength ? 1 / std::sqrt(3.0f) : f == Factoring::kPlane ? 0.5f : 1.0f;
  chroma[0] = chroma[1] = chroma[2] = v;
}

}  // namespace ptm
