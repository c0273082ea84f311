// The relightable model every reader produces and every renderer evaluates.
//
// Values are normalised: 1.0 is the full scale of the photos the model was fitted to
// (`value_max`: 255 for 8-bit photos, 65535 for 16-bit, 1 for float), so a render times
// value_max lands in the photos' own value space.
//
// Per pixel, for a light l with basis weights w(l):
//   rgb factoring:         C_c = sum_k coeff[c][k] w_k        (one plane per channel)
//   malzbender / length:   C_c = chroma_c * L,  L = sum_k coeff[0][k] w_k
//   plane (the report's):  l = sum_k coeff[0][k] w_k,  P = chroma (on r+g+b = 3/2)
//                          C_c = P_c + l * (l < 0 ? P_c : 1 - P_c)
// Grey models (channels == 1) use the rgb factoring with one plane.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "capture/encoding.h"
#include "model/basis.h"
#include "model/large_buffer.h"
#include "model/learned.h"

namespace ptm {

enum class Factoring { kRgb, kMalzbender, kLength, kPlane };

std::string FactoringName(Factoring f);  // "rgb", "malzbender", "length", "plane".
bool ParseFactoring(const std::string& name, Factoring* f);

struct Model {
  int width = 0;
  int height = 0;
  Basis basis = Basis::kPtm;
  Factoring factoring = Factoring::kRgb;
  int channels = 3;            // Output colour channels: 1 (grey) or 3 (RGB order, not BGR).
  double value_max = 255.0;    // Full scale of the photos (see above).
  // The fit space: false, the coefficients model the photographs' code values (what is
  // displayed); true, they model linear light and renders re-encode it with `encoding`.
  bool linear_light = false;
  // How the photographs encoded light (capture/encoding.h), with why: what a linear-light
  // model's renders are re-encoded with, and what the model's values mean.
  Encoding encoding = Encoding::Srgb("assumed");
  std::string light_frame = "object";

  // coeffs[((row * width + col) * CoeffPlanes() + plane) * Terms() + term], rows top first.
  FloatBuffer coeffs;
  // chroma[(row * width + col) * 3 + c], RGB; empty for the rgb factoring.
  FloatBuffer chroma;
  // Whether the model records each pixel's coverage: the share of the photographs that saw it
  // (validity masks). 0 is an empty pixel, which renderers show as empty (transparent),
  // never as its coefficients (zero). Without it every pixel is covered.
  bool has_coverage = false;
  FloatBuffer coverage;  // [row * width + col], when has_coverage.

  // A learned kind (model/learned.h): its tables, shared by copies of the model; null for the
  // polynomial bases. Its pixels hold `planes` coefficients in one plane (rgb factoring, 3
  // channels), and `basis` is unused.
  std::shared_ptr<const LearnedTables> learned;

  bool Learned() const { return learned != nullptr; }
  // "ptm", "hsh4", "hsh9", "hsh16" or the learned kind ("rbf").
  std::string KindName() const { return learned ? learned->kind : BasisName(basis); }
  int Terms() const { return learned ? learned->planes : BasisTerms(basis); }
  int CoeffPlanes() const { return learned || factoring != Factoring::kRgb ? 1 : channels; }
  size_t Pixels() const { return static_cast<size_t>(width) * height; }
  size_t FloatsPerPixel() const { return static_cast<size_t>(CoeffPlanes()) * Terms(); }
  const float* CoeffsAt(int row, int col) const {
    return coeffs.data() + (static_cast<size_t>(row) * width + col) * FloatsPerPixel();
  }
  float* CoeffsAt(int row, int col) {
    return coeffs.data() + (static_cast<size_t>(row) * width + col) * FloatsPerPixel();
  }
  bool Empty(size_t pixel) const { return has_coverage && coverage[pixel] <= 0; }
  // Allocates coeffs (chroma for factored models, coverage when recorded) for the size and kind.
  void Allocate();
  // Throws InputError when sizes and vector lengths disagree (readers call it).
  void Validate(const std::string& source) const;
};

// The weights of one light for every pixel of the model: its basis' terms, or a learned kind's
// 3 x (K + 1) (up to kMaxLightWeights floats).
void EvalLightWeights(const Model& model, const Eigen::Vector3d& light, float* w);
// Colour of one pixel (RGB, normalised) under the weights `w` of EvalLightWeights.
void EvalPixel(const Model& model, size_t pixel, const float* w, float* rgb);
// EvalPixel of a learned model's `count` pixels from `first` (a row, say) into rgb[3 * i + c],
// vectorised over the K coefficients (AVX2/FMA where built with it; the same sums otherwise).
void EvalLearnedPixels(const Model& model, size_t first, int count, const float* w, float* rgb);

}  // namespace ptm
