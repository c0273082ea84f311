// Reflectance bases: the PTM biquadratic (Malzbender 2001) and hemispherical harmonics with
// 4, 9 and 16 terms (Gautron et al. 2004), with the exact weights formats.md gives.
#pragma once

#include <Eigen/Core>
#include <string>

namespace ptm {

enum class Basis { kPtm, kHsh4, kHsh9, kHsh16 };

inline constexpr int kMaxTerms = 16;

int BasisTerms(Basis basis);                 // 6, 4, 9, 16.
std::string BasisName(Basis basis);          // "ptm", "hsh4", "hsh9", "hsh16".
bool ParseBasis(const std::string& name, Basis* basis);  // Inverse of BasisName.

// Weights of each term for a unit light (x right, y up, z to camera), written to
// weights[0..BasisTerms). PTM: (lu^2, lv^2, lu lv, lu, lv, 1). HSH: theta is clamped to
// pi/2 - 0.04 as RTIViewer does, so grazing and below-horizon lights stay finite.
void EvalBasis(Basis basis, const Eigen::Vector3d& light, double* weights);
void EvalBasis(Basis basis, const Eigen::Vector3d& light, float* weights);

}  // namespace ptm
