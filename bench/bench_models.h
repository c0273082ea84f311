// Synthetic models for the render benchmarks: coefficients uniform in [-0.3, 0.3], chroma
// around 0.5, a fixed seed so every run renders the same data.
#pragma once

#include <cmath>
#include <memory>
#include <random>

#include "model/model.h"

namespace ptm::bench {

inline void FillRandomModel(int width, int height, Basis basis, Factoring factoring, Model* m) {
  m->width = width, m->height = height;
  m->basis = basis;
  m->factoring = factoring;
  m->Allocate();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (float& v : m->coeffs) v = u(rng);
  for (float& v : m->chroma) v = 0.5f + u(rng);
}
inline void FillRandomModel(int size, Basis basis, Factoring factoring, Model* m) {
  FillRandomModel(size, size, basis, factoring, m);
}

// A learned model (kind `rbf`, width x height, `planes` coefficients per pixel) of `lights` lights on a spiral
// over the upper hemisphere, with random tables: rendering cost does not depend on their values,
// only on K (3 (K + 1) weights per light, K coefficients per pixel).
inline void FillRandomLearnedModel(int width, int height, int planes, Model* m, int lights = 40) {
  auto tables = std::make_shared<LearnedTables>();
  tables->planes = planes;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (int i = 0; i < lights; ++i) {
    const double z = 0.2 + 0.75 * (i + 0.5) / lights, r = std::sqrt(1 - z * z), a = 2.39996 * i;
    tables->lights.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  const size_t n = lights, k = planes;
  tables->interp.resize(3 * (n + kLearnedTrendTerms) * (k + 1));
  for (float& v : tables->interp) v = u(rng) / static_cast<float>(n);
  tables->mean.assign(3 * n, 0.5f);
  tables->basis.resize(3 * n * k);
  for (float& v : tables->basis) v = u(rng);
  tables->luminance_ptm.resize(6 * (k + 1));
  for (float& v : tables->luminance_ptm) v = u(rng);
  tables->Prepare();
  m->width = width, m->height = height;
  m->factoring = Factoring::kRgb;
  m->learned = tables;
  m->Allocate();
  for (float& v : m->coeffs) v = u(rng);
}

}  // namespace ptm::bench
