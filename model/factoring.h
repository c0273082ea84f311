// Colour factorings (design.md, the report): a colour C is split into a per-pixel chroma and
// a per-sample scalar "luminance" that the basis fits. Values are normalised (1 = full scale).
//
//   malzbender: L = (r + g + b) / 3,  chroma = C / L          reconstruct chroma * L
//   length:     L = |C|,               chroma = C / |C|        reconstruct chroma * L
//   plane:      P = C projected onto r + g + b = 3/2 along the ray from black (dark side)
//               or from white (light side); l = s/1.5 - 1 (dark) or (s - 1.5)/1.5 (light),
//               s = r + g + b, so l is -1 at black, 0 at mid-grey, +1 at white.
//               reconstruct P + l * (l < 0 ? P : 1 - P)
#pragma once

#include "model/model.h"

namespace ptm {

// Luminance and chroma of one colour; returns false when the chroma is undefined (black for
// malzbender/length), in which case the sample must not enter the chroma average.
bool FactorColour(Factoring f, const float* rgb, float* lum, float* chroma);

// The luminance that brings `chroma` closest (least squares) to `rgb`: the report's refit.
float RefitLuminance(Factoring f, const float* rgb, const float* chroma);

// Colour from chroma and luminance (the reconstruction above).
void ReconstructColour(Factoring f, const float* chroma, float lum, float* rgb);

// Chroma when no sample was usable (a black pixel): grey.
void DefaultChroma(Factoring f, float* chroma);

}  // namespace ptm
