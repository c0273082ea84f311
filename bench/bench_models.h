// Synthetic models for the render benchmarks: coefficients uniform in [-0.3, 0.3], chroma
// around 0.5, a fixed seed so every run renders the same data.
#pragma once

#include <random>

#include "model/model.h"

namespace ptm::bench {

inline void FillRandomModel(int size, Basis basis, Factoring factoring, Model* m) {
  m->width = m->height = size;
  m->basis = basis;
  m->factoring = factoring;
  m->Allocate();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (float& v : m->coeffs) v = u(rng);
  for (float& v : m->chroma) v = 0.5f + u(rng);
}

}  // namespace ptm::bench
