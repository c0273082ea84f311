// Models for the GL-versus-CPU tests: every basis and factoring, grey and colour, with
// coefficients around a plausible brightness so most renders land inside 0..1 and the 8-bit
// comparison is not blunted by clamping.
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "model/model.h"

namespace ptm::test {

struct GlModelKind {
  Basis basis = Basis::kPtm;
  Factoring factoring = Factoring::kRgb;
  int channels = 3;
  std::string Name() const {
    return BasisName(basis) + "_" + FactoringName(factoring) + (channels == 1 ? "_grey" : "");
  }
};

// Random coefficients in [-spread, spread], the constant term lifted so the render is about
// mid-grey (plane luminance about 0), chroma in 0.2..0.9 (on r+g+b = 3/2 for the plane).
inline Model GlTestModel(const GlModelKind& kind, int width, int height, unsigned seed,
                         float spread = 0.15f) {
  Model m;
  m.width = width;
  m.height = height;
  m.basis = kind.basis;
  m.factoring = kind.factoring;
  m.channels = kind.channels;
  m.Allocate();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-spread, spread), c(0.2f, 0.9f);
  for (float& v : m.coeffs) v = u(rng);
  // Weight of the constant term: 1 for PTM (term 5), 1/sqrt(2 pi) for HSH (term 0).
  const int constant = kind.basis == Basis::kPtm ? 5 : 0;
  const float lift = kind.factoring == Factoring::kPlane ? 0.0f
                     : kind.basis == Basis::kPtm         ? 0.5f
                                                         : 1.2533f;
  for (size_t i = constant; i < m.coeffs.size(); i += m.Terms()) m.coeffs[i] += lift;
  for (size_t p = 0; p < m.chroma.size(); p += 3) {
    float rgb[3] = {c(rng), c(rng), c(rng)};
    const float scale =
        kind.factoring == Factoring::kPlane ? 1.5f / (rgb[0] + rgb[1] + rgb[2]) : 1.0f;
    for (int k = 0; k < 3; ++k) m.chroma[p + k] = rgb[k] * scale;
  }
  return m;
}

// Mean and largest difference between two 8-bit (or 16-bit, in 8-bit units) images.
struct LevelDifference {
  double mean = 0;
  double max = 0;
};
inline LevelDifference CompareLevels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat fa, fb, diff;
  const double to_8bit = a.depth() == CV_16U ? 255.0 / 65535.0 : 1.0;
  a.convertTo(fa, CV_64F, to_8bit);
  b.convertTo(fb, CV_64F, to_8bit);
  cv::absdiff(fa, fb, diff);
  diff = diff.reshape(1);
  LevelDifference d;
  d.mean = cv::mean(diff)[0];
  cv::minMaxLoc(diff, nullptr, &d.max);
  return d;
}

}  // namespace ptm::test
