#include "fit/lamp_check.h"

#include <cmath>
#include <cstdio>

#include "model/basis.h"
#include "model/light_solve.h"

namespace ptm {
namespace {

constexpr float kClipped =
    1.0f - 0.5f / 255;  // At full scale, to half an 8-bit level (as the fit).

}  // namespace

std::string LampCheck::Describe() const {
  char text[200];
  std::snprintf(
      text, sizeof text,
      "held-out error %.2f levels with the near lamps, %.2f with distant lights (%s, %ld pixels)",
      near_rms * 255, distant_rms * 255, BasisName(basis).c_str(), samples);
  return text;
}

double PhotoLeaveOneOutRms(const SampleSet& samples, const FitLights& lights, Basis basis,
                           const FitOptions& options, long* compared) {
  const int n = static_cast<int>(lights.size()), cn = samples.channels;
  const SampleSpace space(options.encoding, options.fit_space);
  const cv::Size size(samples.width, samples.height);
  const std::vector<SampleGroup> groups =
      GroupSamples(samples, lights, options.tile_tolerance_deg, 256);
  LightSolveOptions solve_options = options.solve;
  solve_options.fail_if_ill_conditioned = false;
  std::vector<float> corrected(static_cast<size_t>(n) * cn);
  std::vector<double> irradiance(n);
  Eigen::VectorXd y(n), fitted(n), inv_one_minus_h(n);
  double sum = 0;
  long count = 0, pixels = 0;
  for (const SampleGroup& group : groups) {
    const LightSolve solve = SolveLights(basis, group.directions, solve_options);
    for (int i = 0; i < n; ++i) inv_one_minus_h(i) = 1.0 / std::max(1e-6, 1.0 - solve.leverage(i));
    for (size_t s : group.samples) {
      if (!samples.Complete(s)) continue;
      const float* raw = samples.Values(s);
      const cv::Point p = samples.At(s);
      for (int i = 0; i < n; ++i) irradiance[i] = SeeLamp(lights, i, p.x, p.y, size).irradiance;
      CorrectedSample(samples, lights, s, true, space, corrected.data());
      ++pixels;
      for (int c = 0; c < cn; ++c) {
        for (int i = 0; i < n; ++i) y(i) = corrected[i * cn + c];
        fitted.noalias() = solve.design * (solve.pinv * y);
        for (int i = 0; i < n; ++i) {
          const double left_out =
              y(i) - (y(i) - fitted(i)) * inv_one_minus_h(i);  // Its prediction.
          const double light =
              space.Proportional() ? left_out : space.ToLight(static_cast<float>(left_out));
          const double back = light * irradiance[i];
          const double predicted =
              space.Proportional() ? back : space.ToFit(static_cast<float>(std::max(0.0, back)));
          double error = raw[i * cn + c] - predicted;
          if (raw[i * cn + c] >= kClipped && error < 0) error = 0;  // "At least" full scale.
          sum += error * error;
          ++count;
        }
      }
    }
  }
  if (compared) *compared = pixels;
  return count ? std::sqrt(sum / count) : 0;
}

LampCheck CheckLamps(const SampleSet& samples, const FitLights& near, const FitLights& distant,
                     Basis basis, const FitOptions& options) {
  LampCheck check;
  check.ran = true;
  check.basis = basis;
  // Both at the powers given (none estimated): the check is of the geometry, and estimated
  // powers would give the near model a free parameter per image that the distant one lacks.
  FitLights lamps = near;
  lamps.power = distant.power;
  check.near_rms = PhotoLeaveOneOutRms(samples, lamps, basis, options, &check.samples);
  check.distant_rms = PhotoLeaveOneOutRms(samples, distant, basis, options);
  return check;
}

}  // namespace ptm
