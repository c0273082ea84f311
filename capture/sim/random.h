// Deterministic randomness for the simulator: a counter-based hash (the same seed gives the same
// scene on any thread count), a small per-row Gaussian generator for sensor noise, and smooth
// fractal value noise with an analytic gradient (fine surface texture, albedo variation).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace ptm::sim {

// SplitMix64 finaliser: a well-mixed 64-bit hash of `x`.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline uint64_t Hash(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0) {
  return Mix64(Mix64(Mix64(Mix64(a) ^ b) ^ c) ^ d);
}

// Uniform in [-1, 1) from the top 53 bits of a hash.
inline double HashToSigned(uint64_t h) { return (h >> 11) * (2.0 / 9007199254740992.0) - 1.0; }

// Standard normal deviates from one stream: SplitMix64 state and Marsaglia's polar method (no
// trigonometry; both deviates of each accepted pair are used).
class GaussianStream {
 public:
  explicit GaussianStream(uint64_t seed) : state_(seed) {}
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = Signed(), v = Signed();
      s = u * u + v * v;
    } while (s >= 1 || s == 0);
    const double k = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * k;
    has_spare_ = true;
    return u * k;
  }

 private:
  double Signed() {
    state_ += 0x9E3779B97F4A7C15ull;
    return HashToSigned(Mix64(state_));
  }
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Value with its gradient, in the units of the caller's coordinates.
struct NoiseSample {
  double value = 0, dx = 0, dy = 0;
};

// One octave of value noise: random lattice values in [-1, 1] on the integer grid, blended with
// the quintic fade 6t^5 - 15t^4 + 10t^3 (C2, so normals from its gradient are smooth).
inline NoiseSample ValueNoise(double x, double y, uint64_t seed) {
  double fx = std::floor(x), fy = std::floor(y);
  int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  auto fade = [](double t) { return t * t * t * (t * (t * 6 - 15) + 10); };
  auto dfade = [](double t) { return 30 * t * t * (t * (t - 2) + 1); };
  // One mix per lattice point (the noise is evaluated per pixel per octave, so this is hot).
  auto lattice = [seed](int64_t i, int64_t j) {
    return HashToSigned(Mix64(seed ^ (static_cast<uint64_t>(i) * 0xD6E8FEB86659FD93ull) ^
                              (static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full)));
  };
  double v00 = lattice(ix, iy), v10 = lattice(ix + 1, iy);
  double v01 = lattice(ix, iy + 1), v11 = lattice(ix + 1, iy + 1);
  double sx = fade(tx), sy = fade(ty);
  double a = v00 + (v10 - v00) * sx, b = v01 + (v11 - v01) * sx;
  NoiseSample s;
  s.value = a + (b - a) * sy;
  s.dx = dfade(tx) * ((v10 - v00) + ((v11 - v01) - (v10 - v00)) * sy);
  s.dy = dfade(ty) * (b - a);
  return s;
}

// Fractal sum of `octaves` octaves (frequency doubling, amplitude halving), normalised so the
// result stays in [-1, 1]. `scale` is the feature size of the first octave, in the units of x, y.
// The per-octave seeds are derived once, not per sample.
class FractalNoise {
 public:
  static constexpr int kMaxOctaves = 12;
  FractalNoise(double scale, int octaves, uint64_t seed)
      : octaves_(std::clamp(octaves, 1, kMaxOctaves)), frequency_(1 / scale) {
    double amplitude = 1, total = 0;
    for (int o = 0; o < octaves_; ++o) {
      seeds_[o] = Hash(seed, 0x6F637461ull, o);
      total += amplitude;
      amplitude *= 0.5;
    }
    norm_ = 1 / total;
  }
  NoiseSample operator()(double x, double y) const {
    NoiseSample sum;
    double amplitude = norm_, frequency = frequency_;
    for (int o = 0; o < octaves_; ++o) {
      NoiseSample n = ValueNoise(x * frequency, y * frequency, seeds_[o]);
      sum.value += amplitude * n.value;
      sum.dx += amplitude * frequency * n.dx;
      sum.dy += amplitude * frequency * n.dy;
      amplitude *= 0.5;
      frequency *= 2;
    }
    return sum;
  }

 private:
  int octaves_;
  double frequency_, norm_ = 1;
  uint64_t seeds_[kMaxOctaves] = {};
};

}  // namespace ptm::sim
