#include "fit/sample_set.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>

#include "capture/base/error.h"

namespace ptm {

void SampleSet::Choose(int width, int height, int count, int cn, int n_lights) {
  channels = cn;
  lights = n_lights;
  pixels.clear();
  const double total = static_cast<double>(width) * height;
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

std::vector<BasisScore> ScoreBases(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                                   const FitOptions& options) {
  std::vector<BasisScore> scores;
  const int n = static_cast<int>(lights.size());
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
    LightSolve solve = SolveLights(basis, lights, solve_options);
    score.condition = solve.condition;
    if (!solve.warning.empty()) {
      score.reason = "ill-conditioned (condition number " + std::to_string(solve.condition) + ")";
      scores.push_back(score);
      continue;
    }
    const Eigen::MatrixXd hat = solve.design * solve.pinv;  // N x N
    Eigen::VectorXd inv_one_minus_h(n);
    for (int i = 0; i < n; ++i) inv_one_minus_h(i) = 1.0 / std::max(1e-6, 1.0 - solve.leverage(i));
    double sum = 0;
    long count = 0;
    Eigen::VectorXd y(n);
    for (size_t s = 0; s < samples.pixels.size(); ++s) {
      for (int c = 0; c < samples.channels; ++c) {
        for (int i = 0; i < n; ++i) y(i) = samples.values[(s * n + i) * samples.channels + c];
        const Eigen::VectorXd loo = (y - hat * y).cwiseProduct(inv_one_minus_h);
        sum += loo.squaredNorm();
        count += n;
      }
    }
    score.eligible = true;
    score.loo_rmse = count ? std::sqrt(sum / count) : 0;
    scores.push_back(score);
  }
  return scores;
}

void ResidualStatistics(const Model& model, const SampleSet& samples,
                        const std::vector<Eigen::Vector3d>& lights, FitSummary* summary,
                        const std::vector<size_t>* model_pixels) {
  const int n = static_cast<int>(lights.size()), cn = samples.channels;
  const std::vector<size_t>& at = model_pixels ? *model_pixels : samples.pixels;
  std::vector<float> weights(static_cast<size_t>(n) * kMaxTerms);
  for (int i = 0; i < n; ++i) EvalBasis(model.basis, lights[i], weights.data() + i * kMaxTerms);
  const size_t per_sample = static_cast<size_t>(n) * cn;
  FloatBuffer errors(samples.pixels.size() * per_sample);  // Laid out like samples.values.
  std::mutex mutex;
  double sum = 0;
  cv::parallel_for_(cv::Range(0, static_cast<int>(samples.pixels.size())), [&](const cv::Range& range) {
    double part = 0;
    for (int s = range.start; s < range.end; ++s) {
      for (int i = 0; i < n; ++i) {
        float rgb[3];
        EvalPixel(model, at[s], weights.data() + i * kMaxTerms, rgb);
        for (int c = 0; c < cn; ++c) {
          const size_t j = s * per_sample + static_cast<size_t>(i) * cn + c;
          const float e = std::abs(rgb[c] - samples.values[j]);
          errors[j] = e;
          part += static_cast<double>(e) * e;
        }
      }
    }
    std::lock_guard lock(mutex);
    sum += part;
  }, 64);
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
