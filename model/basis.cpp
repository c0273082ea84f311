#include "model/basis.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ptm {

int BasisTerms(Basis basis) {
  switch (basis) {
    case Basis::kPtm: return 6;
    case Basis::kHsh4: return 4;
    case Basis::kHsh9: return 9;
    case Basis::kHsh16: return 16;
  }
  return 0;
}

std::string BasisName(Basis basis) {
  switch (basis) {
    case Basis::kPtm: return "ptm";
    case Basis::kHsh4: return "hsh4";
    case Basis::kHsh9: return "hsh9";
    case Basis::kHsh16: return "hsh16";
  }
  return "?";
}

bool ParseBasis(const std::string& name, Basis* basis) {
  for (Basis b : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16})
    if (BasisName(b) == name) return *basis = b, true;
  return false;
}

void EvalBasis(Basis basis, const Eigen::Vector3d& light, double* w) {
  const double x = light.x(), y = light.y(), z = light.z();
  if (basis == Basis::kPtm) {
    w[0] = x * x, w[1] = y * y, w[2] = x * y, w[3] = x, w[4] = y, w[5] = 1.0;
    return;
  }
  constexpr double pi = std::numbers::pi;
  const double theta = std::min(std::acos(std::clamp(z, -1.0, 1.0)), pi / 2 - 0.04);
  double phi = std::atan2(y, x);
  if (phi < 0) phi += 2 * pi;
  const double c = std::cos(theta);
  const double q = c - c * c;         // (1 - x^2)/4 with x = 2c - 1
  const double sq = std::sqrt(q);
  const double t = 2 * c - 1;         // Shifted Legendre argument.
  w[0] = 1 / std::sqrt(2 * pi);
  w[1] = std::sqrt(6 / pi) * std::cos(phi) * sq;
  w[2] = std::sqrt(3 / (2 * pi)) * t;
  w[3] = std::sqrt(6 / pi) * std::sin(phi) * sq;
  if (basis == Basis::kHsh4) return;
  w[4] = std::sqrt(30 / pi) * std::cos(2 * phi) * (-q);
  w[5] = std::sqrt(30 / pi) * std::cos(phi) * t * sq;
  w[6] = std::sqrt(5 / (2 * pi)) * (1 - 6 * c + 6 * c * c);
  w[7] = std::sqrt(30 / pi) * std::sin(phi) * t * sq;
  w[8] = std::sqrt(30 / pi) * std::sin(2 * phi) * (-q);
  if (basis == Basis::kHsh9) return;
  // Order 3, same construction (sqrt(2) K_l^m P_l^m(2c - 1), with the sign convention of the
  // 9-term weights above: the Condon-Shortley phase negated for m != 0). s = sqrt(1 - t^2).
  const double s = 2 * sq;
  const double p30 = 0.5 * (5 * t * t * t - 3 * t);
  const double p31 = 1.5 * (5 * t * t - 1) * s;
  const double p32 = -15 * t * s * s;
  const double p33 = 15 * s * s * s;
  const double k30 = std::sqrt(7 / (2 * pi));
  const double k31 = std::sqrt(7 / (24 * pi));
  const double k32 = std::sqrt(7 / (240 * pi));
  const double k33 = std::sqrt(7 / (1440 * pi));
  w[9] = k33 * p33 * std::cos(3 * phi);
  w[10] = k32 * p32 * std::cos(2 * phi);
  w[11] = k31 * p31 * std::cos(phi);
  w[12] = k30 * p30;
  w[13] = k31 * p31 * std::sin(phi);
  w[14] = k32 * p32 * std::sin(2 * phi);
  w[15] = k33 * p33 * std::sin(3 * phi);
}

void EvalBasis(Basis basis, const Eigen::Vector3d& light, float* weights) {
  double w[kMaxTerms];
  EvalBasis(basis, light, w);
  for (int i = 0; i < BasisTerms(basis); ++i) weights[i] = static_cast<float>(w[i]);
}

}  // namespace ptm
