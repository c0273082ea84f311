// The sRGB transfer functions on normalised values (0..1), for every stage that reads or writes
// photographs' code values: the fit's sample decoder, the renderers' re-encoding, register.
#pragma once

#include <cmath>

namespace ptm {

inline float SrgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

inline float LinearToSrgb(float v) {
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

}  // namespace ptm
