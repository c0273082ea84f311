// How far a model written to a .ptm and read back may render from the model it was written
// from: the quantisation bound shared by ptm_format_test and ptm_sink_test.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "model/basis.h"
#include "model/model.h"

namespace ptm::test {

// The six scales of a .ptm's header (its fifth line).
inline std::vector<double> ScalesOf(const std::string& file) {
  std::istringstream in(file);
  std::string line;
  for (int i = 0; i < 4; ++i) std::getline(in, line);
  std::vector<double> s(6);
  for (double& v : s) in >> v;
  return s;
}

// Chroma bytes are rounded: half a level.
inline constexpr double kChromaError = 0.5 / 255;
// Float storage and evaluation: a few ulps of values near 1, far below a step (>= 1e-3 here).
inline constexpr double kFloatSlack = 1e-5;

// Each coefficient of `written` is within `steps` quantisation steps (scale_k output units) of
// `original`'s, so a render at light l moves by at most
//   L: sum_k steps scale_k |w_k(l)| / 255,   C = chroma * L: chroma' dL + dchroma |L|.
inline void ExpectRendersWithinBound(const Model& original, const Model& written, const std::vector<double>& scale,
                                     double steps, const std::vector<Eigen::Vector3d>& lights) {
  for (const Eigen::Vector3d& light : lights) {
    float w[kMaxTerms];
    EvalBasis(Basis::kPtm, light, w);
    double dl = 0;
    for (int k = 0; k < 6; ++k) dl += steps * scale[k] * std::abs(w[k]) / 255;
    for (size_t i = 0; i < original.Pixels(); ++i) {
      float ca[3], cb[3];
      EvalPixel(original, i, w, ca);
      EvalPixel(written, i, w, cb);
      double l = 0;
      for (int k = 0; k < 6; ++k) l += original.coeffs[i * original.FloatsPerPixel() + k] * w[k];
      for (int c = 0; c < 3; ++c) {
        const double bound = original.factoring == Factoring::kRgb
                                 ? dl
                                 : written.chroma[i * 3 + c] * dl + kChromaError * std::abs(l);
        ASSERT_NEAR(ca[c], cb[c], bound + kFloatSlack) << "pixel " << i << " channel " << c;
      }
    }
  }
}

}  // namespace ptm::test
