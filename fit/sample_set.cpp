#include "fit/sample_set.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>

#include "capture/base/error.h"

namespace ptm {
namespace {
constexpr float kClippedSample = 1.0f - 0.5f / 255;  // At full scale, to half an 8-bit level.
}  // namespace

void SampleSet::Choose(int w, int h, int count, int cn, int n_lights) {
  width = w, height = h;
  channels = cn;
  lights = n_lights;
  pixels.clear();
  const double total = static_cast<double>(w) * h;
  const int stride = std::max(1, static_cast<int>(std::floor(std::sqrt(total / std::max(count, 1)))));
  for (int r = stride / 2; r < height; r += stride)
    for (int c = stride / 2; c < width; c += stride) pixels.push_back(static_cast<size_t>(r) * width + c);
  // Zeros without a pass over them: the pages are first touched by GatherBand, in parallel.
  values = FloatBuffer(pixels.size() * lights * channels);
}

void SampleSet::GatherBand(const cv::Mat& band, int row0, int rows, int width, int light,
                           const SampleDecoder& decoder) {
  const size_t first = static_cast<size_t>(row0) * width, last = static_cast<size_t>(row0 + rows) * width;
  auto it = std::lower_bound(pixels.begin(), pixels.end(), first);
  for (; it != pixels.end() && *it < last; ++it) {
    const size_t s = static_cast<size_t>(it - pixels.begin());
    const int r = static_cast<int>(*it / width) - row0, c = static_cast<int>(*it % width);
    decoder.Pixels(band, r, c, c + 1, &values[(s * lights + light) * channels]);
  }
}

void SampleSet::MarkInvalid(int light, const cv::Mat& valid, int row0) {
  const size_t first = static_cast<size_t>(row0) * width,
               last = static_cast<size_t>(row0 + valid.rows) * width;
  for (auto it = std::lower_bound(pixels.begin(), pixels.end(), first);
       it != pixels.end() && *it < last; ++it) {
    const int r = static_cast<int>(*it / width) - row0, c = static_cast<int>(*it % width);
    if (valid.at<uint8_t>(r, c) != 0) continue;
    const size_t s = static_cast<size_t>(it - pixels.begin());
    std::fill_n(&values[(s * lights + light) * channels], channels,
                std::numeric_limits<float>::quiet_NaN());
  }
}

bool SampleSet::Complete(size_t s) const {
  const float* v = Values(s);
  for (int j = 0; j < lights * channels; ++j)
    if (std::isnan(v[j])) return false;
  return true;
}

SampleSet SampleSet::InLight(const SampleSpace& space) const {
  SampleSet light = *this;
  light.values = FloatBuffer(values.size());
  for (size_t j = 0; j < values.size(); ++j) light.values[j] = space.ToLight(values[j]);
  return light;
}

namespace {
// Pixels of `rect` (already inside the image) on a grid of about `count` points.
void RegionGrid(const cv::Rect& rect, int width, int count, const std::function<bool(int, int)>& keep,
                std::vector<size_t>* pixels) {
  const double area = static_cast<double>(rect.width) * rect.height;
  const int stride = std::max(1, static_cast<int>(std::ceil(std::sqrt(area / std::max(count, 1)))));
  for (int r = rect.y + stride / 2; r < rect.y + rect.height; r += stride)
    for (int c = rect.x + stride / 2; c < rect.x + rect.width; c += stride)
      if (keep(c, r)) pixels->push_back(static_cast<size_t>(r) * width + c);
}
}  // namespace

void SampleSet::ChooseRegion(int w, int h, const cv::Rect& rect, int count, int cn, int n_lights) {
  width = w, height = h, channels = cn, lights = n_lights;
  pixels.clear();
  RegionGrid(rect & cv::Rect(0, 0, w, h), w, count, [](int, int) { return true; }, &pixels);
  values = FloatBuffer(pixels.size() * lights * channels);
}

void SampleSet::ChooseDisc(int w, int h, const Eigen::Vector3d& disc, int count, int cn, int n_lights) {
  width = w, height = h, channels = cn, lights = n_lights;
  pixels.clear();
  const double r = disc.z() - 2;
  if (r > 1) {
    const cv::Rect box(static_cast<int>(std::floor(disc.x() - r)), static_cast<int>(std::floor(disc.y() - r)),
                       static_cast<int>(std::ceil(2 * r)) + 1, static_cast<int>(std::ceil(2 * r)) + 1);
    // The disc covers pi/4 of its box: ask the grid for that much more.
    RegionGrid(box & cv::Rect(0, 0, w, h), w, static_cast<int>(count * 4 / 3.14159),
               [&](int c, int rr) { return std::hypot(c - disc.x(), rr - disc.y()) <= r; }, &pixels);
  }
  values = FloatBuffer(pixels.size() * lights * channels);
}

std::vector<SampleGroup> GroupSamples(const SampleSet& samples, const FitLights& lights, double tolerance_deg,
                                      int max_groups) {
  const cv::Size size(samples.width, samples.height);
  if (lights.Uniform()) {
    SampleGroup all;
    all.samples.resize(samples.pixels.size());
    for (size_t s = 0; s < all.samples.size(); ++s) all.samples[s] = s;
    all.directions = lights.directions;
    return {all};
  }
  LightTiles tiles(lights, size, tolerance_deg);
  const double merge = std::sqrt(static_cast<double>(tiles.cols()) * tiles.rows() / std::max(1, max_groups));
  if (merge > 1) tiles = LightTiles(lights, size, tolerance_deg * std::ceil(merge));
  std::vector<SampleGroup> groups(static_cast<size_t>(tiles.cols()) * tiles.rows());
  for (size_t s = 0; s < samples.pixels.size(); ++s) {
    const cv::Point p = samples.At(s);
    groups[static_cast<size_t>(p.y / tiles.tile_px()) * tiles.cols() + p.x / tiles.tile_px()].samples.push_back(s);
  }
  std::vector<SampleGroup> used;
  for (size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].samples.empty()) continue;
    groups[g].directions = tiles.DirectionsAt(static_cast<int>(g % tiles.cols()), static_cast<int>(g / tiles.cols()));
    used.push_back(std::move(groups[g]));
  }
  return used;
}

void CorrectedSample(const SampleSet& samples, const FitLights& lights, size_t s, bool with_power,
                     const SampleSpace& space, float* out) {
  const cv::Point p = samples.At(s);
  const cv::Size size(samples.width, samples.height);
  const float* v = samples.Values(s);
  for (int i = 0; i < samples.lights; ++i) {
    double irradiance = SeeLamp(lights, i, p.x, p.y, size).irradiance;
    if (!with_power) irradiance /= lights.Power(i);
    const float inv = static_cast<float>(1 / irradiance);
    for (int c = 0; c < samples.channels; ++c) {
      const float x = v[i * samples.channels + c];
      out[i * samples.channels + c] = space.Proportional() ? x * inv : space.ToFit(space.ToLight(x) * inv);
    }
  }
}

std::vector<BasisScore> ScoreBases(const SampleSet& samples, const FitLights& lights, const FitOptions& options) {
  std::vector<BasisScore> scores;
  const int n = static_cast<int>(lights.size()), cn = samples.channels;
  const std::vector<SampleGroup> groups = GroupSamples(samples, lights, options.tile_tolerance_deg, 256);
  const bool divide = !lights.UnitIrradiance();
  const SampleSpace space(options.encoding, options.fit_space);
  std::vector<float> corrected(static_cast<size_t>(n) * cn);  // One sample's, as it is scored.
  for (Basis basis : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16}) {
    BasisScore score;
    score.basis = basis;
    const int terms = BasisTerms(basis);
    if (n < terms + options.min_extra_lights) {
      score.reason = std::to_string(n) + " lights, needs at least " +
                     std::to_string(terms + options.min_extra_lights);
      scores.push_back(score);
      continue;
    }
    LightSolveOptions solve_options = options.solve;
    solve_options.fail_if_ill_conditioned = false;
    double sum = 0;
    long count = 0;
    for (const SampleGroup& group : groups) {
      LightSolve solve = SolveLights(basis, group.directions, solve_options);
      score.condition = std::max(score.condition, solve.condition);
      if (!solve.warning.empty()) break;
      Eigen::VectorXd inv_one_minus_h(n);
      for (int i = 0; i < n; ++i) inv_one_minus_h(i) = 1.0 / std::max(1e-6, 1.0 - solve.leverage(i));
      Eigen::VectorXd y(n), fitted(n);
      for (size_t s : group.samples) {
        if (!samples.Complete(s)) continue;  // Scored on the pixels every image saw.
        const float* raw = samples.Values(s);
        if (divide) CorrectedSample(samples, lights, s, true, space, corrected.data());
        const float* v = divide ? corrected.data() : raw;
        for (int c = 0; c < cn; ++c) {
          for (int i = 0; i < n; ++i) y(i) = v[i * cn + c];
          fitted.noalias() = solve.design * (solve.pinv * y);
          Eigen::VectorXd loo = (y - fitted).cwiseProduct(inv_one_minus_h);
          // A clipped sample says "at least": predicting more than it is no error (as the fit
          // censors it). Without this, a basis that bends to the plateau wins and then
          // extrapolates wildly where a near lamp clips half the image.
          for (int i = 0; i < n; ++i)
            if (raw[i * cn + c] >= kClippedSample && loo(i) < 0) loo(i) = 0;
          sum += loo.squaredNorm();
          count += n;
        }
      }
    }
    if (score.condition > options.solve.max_condition || !std::isfinite(score.condition)) {
      score.reason = "ill-conditioned (condition number " + std::to_string(score.condition) + ")";
      scores.push_back(score);
      continue;
    }
    score.eligible = true;
    score.loo_rmse = count ? std::sqrt(sum / count) : 0;
    scores.push_back(score);
  }
  return scores;
}

void ResidualStatistics(const Model& model, const SampleSet& samples, const FitLights& lights, const FitOptions& options,
                        FitSummary* summary, const std::vector<size_t>* model_pixels) {
  const double tolerance_deg = options.tile_tolerance_deg;
  const SampleSpace space(options.encoding, options.fit_space);
  const int n = static_cast<int>(lights.size()), cn = samples.channels;
  const std::vector<size_t>& at = model_pixels ? *model_pixels : samples.pixels;
  // The basis weights of each sample's light directions: one set for uniform lights, else the
  // set of its tile (as the fit's, merged into at most 1024: exact directions would cost a
  // trigonometric basis per sample, and every tile's set tens of MB for a close lamp).
  const std::vector<SampleGroup> groups = GroupSamples(samples, lights, tolerance_deg, 1024);
  const size_t stride = model.Learned() ? kMaxLightWeights : kMaxTerms;  // Floats of one light's weights.
  std::vector<float> weights_of(groups.size() * n * stride);
  std::vector<int> group_of(samples.pixels.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    for (int i = 0; i < n; ++i)
      EvalLightWeights(model, groups[g].directions[i], weights_of.data() + (g * n + i) * stride);
    for (size_t s : groups[g].samples) group_of[s] = static_cast<int>(g);
  }
  const size_t per_sample = static_cast<size_t>(n) * cn;
  FloatBuffer errors(samples.pixels.size() * per_sample);  // Laid out like samples.values.
  std::mutex mutex;
  double sum = 0;
  cv::parallel_for_(cv::Range(0, static_cast<int>(samples.pixels.size())), [&](const cv::Range& range) {
    double part = 0;
    std::vector<float> divided(per_sample);
    const bool divide = !lights.UnitIrradiance();
    for (int s = range.start; s < range.end; ++s) {
      if (divide) CorrectedSample(samples, lights, s, true, space, divided.data());
      const float* corrected = divide ? divided.data() : samples.Values(s);
      const float* weights = weights_of.data() + static_cast<size_t>(group_of[s]) * n * stride;
      for (int i = 0; i < n; ++i) {
        float rgb[3];
        EvalPixel(model, at[s], weights + i * stride, rgb);
        for (int c = 0; c < cn; ++c) {
          const size_t j = s * per_sample + static_cast<size_t>(i) * cn + c;
          const float v = corrected[static_cast<size_t>(i) * cn + c];
          const float e =
              std::isnan(v) ? -1.0f : std::abs(rgb[c] - v);  // -1: unseen (left out below).
          errors[j] = e;
          if (e >= 0) part += static_cast<double>(e) * e;
        }
      }
    }
    std::lock_guard lock(mutex);
    sum += part;
  }, 64);
  errors.resize(
      static_cast<size_t>(std::remove(errors.begin(), errors.end(), -1.0f) - errors.begin()));
  summary->residual_samples = static_cast<long>(errors.size());
  if (errors.empty()) return;
  summary->residual_rms = std::sqrt(sum / errors.size());
  const size_t p99 = std::min(errors.size() - 1, static_cast<size_t>(0.99 * errors.size()));
  std::nth_element(errors.begin(), errors.begin() + p99, errors.end());
  summary->residual_p99 = errors[p99];
  summary->residual_max = *std::max_element(errors.begin() + p99, errors.end());
  if (!std::isfinite(summary->residual_rms))
    throw NumericalError("the fitted model is not finite at the capture lights");
}

}  // namespace ptm
