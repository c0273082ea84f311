#include "render/derived.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "model/factoring.h"

namespace ptm {

Eigen::MatrixXf HshToPtmMatrix(Basis basis) {
  const int terms = BasisTerms(basis);
  if (basis == Basis::kPtm) return Eigen::MatrixXf::Identity(6, 6);
  // Lights on a regular grid over the hemisphere, above 5 degrees of elevation.
  std::vector<Eigen::Vector3d> lights;
  for (int e = 0; e < 12; ++e) {
    double elevation = (5.0 + e * 85.0 / 11.0) * std::numbers::pi / 180.0;
    int ring = std::max(1, static_cast<int>(std::round(36 * std::cos(elevation))));
    for (int a = 0; a < ring; ++a) {
      double azimuth = 2 * std::numbers::pi * a / ring;
      lights.emplace_back(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                          std::sin(elevation));
    }
  }
  Eigen::MatrixXd ptm(lights.size(), 6), hsh(lights.size(), terms);
  for (size_t i = 0; i < lights.size(); ++i) {
    double wp[6], w[kMaxTerms];  // Rows of a column-major matrix are strided: copy.
    EvalBasis(Basis::kPtm, lights[i], wp);
    EvalBasis(basis, lights[i], w);
    for (int k = 0; k < 6; ++k) ptm(i, k) = wp[k];
    for (int k = 0; k < terms; ++k) hsh(i, k) = w[k];
  }
  return ptm.colPivHouseholderQr().solve(hsh).cast<float>();
}

void LuminancePtm(const Model& model, size_t pixel, const Eigen::MatrixXf& hsh_to_ptm, float* a) {
  const int terms = model.Terms();
  const float* c = model.coeffs.data() + pixel * model.FloatsPerPixel();
  // A learned kind: its stored map from the coefficients to the luminance PTM fit at its lights.
  if (model.learned) return model.learned->LuminancePtm(c, a);
  float lum[kMaxTerms];
  const int planes = model.CoeffPlanes();
  for (int k = 0; k < terms; ++k) {
    float s = 0;
    for (int p = 0; p < planes; ++p) s += c[p * terms + k];
    lum[k] = s / planes;
  }
  for (int i = 0; i < 6; ++i) {
    float s = 0;
    for (int k = 0; k < terms; ++k) s += hsh_to_ptm(i, k) * lum[k];
    a[i] = s;
  }
}

Eigen::Vector3f NormalFromPtm(const float* a) {
  const double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4];
  const double d = 4 * a0 * a1 - a2 * a2;
  const double scale = std::max({std::abs(a0), std::abs(a1), std::abs(a2), 1e-12});
  // Luminance that does not depend on the light (black, flat, saturated): facing the camera.
  if (std::max({std::abs(a0), std::abs(a1), std::abs(a2), std::abs(a3), std::abs(a4)}) < 1e-7)
    return {0, 0, 1};
  if (a0 < 0 && d > 1e-9 * scale * scale) {
    double lu = (a2 * a4 - 2 * a1 * a3) / d, lv = (a2 * a3 - 2 * a0 * a4) / d;
    double r2 = lu * lu + lv * lv;
    if (std::isfinite(r2) && r2 <= 1.0)
      return Eigen::Vector3f(lu, lv, std::sqrt(std::max(0.0, 1.0 - r2)));
  }
  // The maximum lies on the rim: search the circle (lu, lv) = (cos t, sin t), 5-degree steps.
  constexpr int kSteps = 72;
  static const std::array<std::pair<float, float>, kSteps> circle = [] {
    std::array<std::pair<float, float>, kSteps> c;
    for (int i = 0; i < kSteps; ++i)
      c[i] = {static_cast<float>(std::cos(2 * std::numbers::pi * i / kSteps)),
              static_cast<float>(std::sin(2 * std::numbers::pi * i / kSteps))};
    return c;
  }();
  double best = -1e300;
  int best_i = 0;
  for (int i = 0; i < kSteps; ++i) {
    const double u = circle[i].first, v = circle[i].second;
    const double l = a0 * u * u + a1 * v * v + a2 * u * v + a3 * u + a4 * v;
    if (l > best) best = l, best_i = i;
  }
  if (!std::isfinite(best)) return {0, 0, 1};
  return Eigen::Vector3f(circle[best_i].first, circle[best_i].second, 0);
}

void DiffuseGain(const float* a, float nu, float nv, float g, float* out) {
  out[0] = g * a[0];
  out[1] = g * a[1];
  out[2] = g * a[2];
  out[3] = (1 - g) * (2 * a[0] * nu + a[2] * nv) + a[3];
  out[4] = (1 - g) * (2 * a[1] * nv + a[2] * nu) + a[4];
  out[5] = (1 - g) * (a[0] * nu * nu + a[1] * nv * nv + a[2] * nu * nv) + (a[3] - out[3]) * nu +
           (a[4] - out[4]) * nv + a[5];
}

void RenderDerivedRow(const Model& model, const RenderOptions& options, const Eigen::Vector3d& light,
                      size_t row_start, float* dst) {
  static thread_local Basis cached_basis = Basis::kPtm;
  static thread_local Eigen::MatrixXf cached = HshToPtmMatrix(Basis::kPtm);
  if (cached_basis != model.basis) cached = HshToPtmMatrix(model.basis), cached_basis = model.basis;
  const Eigen::MatrixXf& to_ptm = cached;
  float w[kMaxLightWeights], wp[6];
  EvalLightWeights(model, light, w);
  EvalBasis(Basis::kPtm, light, wp);
  const Eigen::Vector3f h = (light.cast<float>() + Eigen::Vector3f(0, 0, 1)).normalized();
  const bool lum_model = model.factoring == Factoring::kMalzbender || model.factoring == Factoring::kLength;
  for (int x = 0; x < model.width; ++x) {
    const size_t pixel = row_start + x;
    float a[6];
    LuminancePtm(model, pixel, to_ptm, a);
    Eigen::Vector3f n = NormalFromPtm(a);
    float* out = dst + 3 * x;
    if (options.mode == RenderMode::kNormals) {
      for (int c = 0; c < 3; ++c) out[c] = 0.5f * (n[c] + 1.0f);
      continue;
    }
    float rgb[3];
    EvalPixel(model, pixel, w, rgb);
    if (model.channels == 1) rgb[1] = rgb[2] = rgb[0];
    if (options.mode == RenderMode::kDiffuseGain) {
      // Factored models reconstruct from the gained luminance; per-channel models scale the
      // colour by the ratio of gained to plain luminance (their mean), so chroma is kept. The
      // plane factoring's luminance is signed (0 at mid-grey), so it must not go by a ratio.
      float gained[6];
      DiffuseGain(a, n.x(), n.y(), static_cast<float>(options.diffuse_gain), gained);
      float plain = 0, boosted = 0;
      for (int k = 0; k < 6; ++k) plain += a[k] * wp[k], boosted += gained[k] * wp[k];
      if (lum_model || model.factoring == Factoring::kPlane) {
        ReconstructColour(model.factoring, model.chroma.data() + pixel * 3, boosted, out);
      } else {
        float ratio = std::abs(plain) > 1e-6f ? boosted / plain : 0.0f;
        for (int c = 0; c < 3; ++c) out[c] = rgb[c] * ratio;
      }
    } else {  // Specular enhancement.
      float s = std::pow(std::max(0.0f, n.dot(h)), static_cast<float>(options.specular_exponent));
      float lum = 0;
      if (lum_model) {
        for (int k = 0; k < model.Terms(); ++k) lum += model.coeffs[pixel * model.FloatsPerPixel() + k] * w[k];
      } else {
        lum = (rgb[0] + rgb[1] + rgb[2]) / 3.0f;
      }
      const float kd = static_cast<float>(options.specular_kd), ks = static_cast<float>(options.specular_ks);
      for (int c = 0; c < 3; ++c) out[c] = kd * rgb[c] + ks * s * lum;
    }
  }
}

}  // namespace ptm
