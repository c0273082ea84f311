// Quantities derived from a model's luminance: the surface normal (the light that maximises
// luminance, Malzbender 2001), diffuse gain and specular enhancement (formats.md). HSH models
// are first projected onto the PTM biquadratic by least squares over the hemisphere, so every
// basis gets the same closed forms.
#pragma once

#include <Eigen/Core>

#include "model/model.h"
#include "render/cpu_render.h"

namespace ptm {

// Luminance PTM coefficients (a0..a5) of one pixel: the luminance plane of a factored model,
// the mean of the channels of an rgb model; HSH is projected with `hsh_to_ptm` (6 x terms).
void LuminancePtm(const Model& model, size_t pixel, const Eigen::MatrixXf& hsh_to_ptm, float* a);

// 6 x BasisTerms(basis) least-squares map from HSH coefficients to PTM coefficients
// (identity for the PTM basis).
Eigen::MatrixXf HshToPtmMatrix(Basis basis);

// The normal from PTM luminance coefficients: the stationary point when it is a maximum
// inside the unit disc, else the best direction on the rim, else (0,0,1).
Eigen::Vector3f NormalFromPtm(const float* a);

// PTM coefficients with diffuse gain g about normal (nu, nv) (formats.md).
void DiffuseGain(const float* a, float nu, float nv, float g, float* out);

// Renders one row in a non-default mode into dst (3 floats per pixel).
void RenderDerivedRow(const Model& model, const RenderOptions& options,
                      const Eigen::Vector3d& light, size_t row_start, float* dst);

}  // namespace ptm
