// The fit of a learned kind: sampling pass, tables (fit/learned_fit.cpp), then one streaming
// pass that projects each pixel's 3N samples onto the K eigen-responses, c = E^T (y - mu), a
// K x 3N matrix product per pixel row.
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/row_reader.h"
#include "fit/gather_samples.h"
#include "fit/learned_fit.h"
#include "model/fit_sink.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
using Clock = std::chrono::steady_clock;
constexpr int kBandRows = 16;

// What a learned fit cannot take (yet): said before any photograph is decoded.
void CheckLearnedOptions(const FitLights& lights, const FitOptions& options) {
  const std::string kind = "--basis " + options.basis;
  if (options.factoring != Factoring::kRgb)
    throw UsageError(kind + " is per channel: use --factoring rgb");
  if (std::any_of(options.valid_masks.begin(), options.valid_masks.end(),
                  [](const fs::path& m) { return !m.empty(); }))
    throw UsageError(
        kind +
        " cannot yet fit photographs with validity masks (a pixel needs every sample); "
        "fit a polynomial basis (hsh4, hsh9, hsh16)");
  if (lights.Near() || !lights.power.empty() || options.power.source != PowerSource::kNone)
    throw UsageError(
        kind + " takes distant lights at equal power only (no lamp positions or flash powers)");
  if (options.planes < 1 || options.planes > kMaxLearnedPlanes)
    throw UsageError("--planes must be 1.." + std::to_string(kMaxLearnedPlanes));
}

// Every pixel's coefficients, band by band into the sink.
long ProjectPass(BandStream& stream, const SampleDecoder& decoder, const LearnedTables& t,
                 bool quiet, FitSink* sink) {
  const int n = static_cast<int>(stream.size()), k = t.planes, width = stream.width(),
            height = stream.height();
  Eigen::MatrixXf proj(k, 3 * n);  // E^T
  Eigen::VectorXf mu(3 * n);
  for (int i = 0; i < 3 * n; ++i) {
    mu[i] = t.mean[i];
    for (int q = 0; q < k; ++q) proj(q, i) = t.basis[static_cast<size_t>(i) * k + q];
  }
  const Eigen::VectorXf offset = proj * mu;
  std::atomic<long> bad{0};
  std::vector<std::string> errors(n);
  Progress progress("fit: projecting", height, quiet);
  stream.Begin();
  for (int row0 = 0; row0 < height; row0 += kBandRows) {
    const int rows = std::min(kBandRows, height - row0);
    cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) try {
          stream.ReadImage(i, rows, 0);
        } catch (const InputError& e) {
          errors[i] = e.what();
        }
    });
    for (const std::string& e : errors)
      if (!e.empty()) throw InputError(e);
    float* coeffs = sink->Coeffs(row0, rows);
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
      Eigen::MatrixXf y(3 * n, width);
      std::vector<float> planar(static_cast<size_t>(3) * width);
      for (int r = range.start; r < range.end; ++r) {
        for (int i = 0; i < n; ++i) {
          bad += decoder.RowPlanar(stream.band(i, 0), r, planar.data());
          for (int c = 0; c < 3; ++c)
            y.row(c * n + i) = Eigen::Map<const Eigen::RowVectorXf>(
                planar.data() + static_cast<size_t>(c) * width, width);
        }
        Eigen::Map<Eigen::MatrixXf> out(coeffs + static_cast<size_t>(r) * width * k, k, width);
        out.noalias() = proj * y;
        out.colwise() -= offset;
        sink->CommitRow(row0, r);
      }
    });
    sink->Commit(row0, rows);
    progress.Advance(rows);
  }
  stream.End();
  return bad;
}
}  // namespace

bool LearnedEligible(const FitLights& lights, const FitOptions& options, int channels,
                     std::string* why) {
  try {
    CheckLearnedOptions(lights, options);
  } catch (const UsageError& e) {
    return *why = e.what(), false;
  }
  if (channels != 3) return *why = "grey photographs", false;
  if (static_cast<int>(lights.size()) < kMinLearnedLights)
    return *why = "fewer than " + std::to_string(kMinLearnedLights) + " lights", false;
  return true;
}

void FitLearnedFromSamples(BandStream& stream, const SampleSet& samples, const LearnedFit& fit,
                           const FitLights& lights, const FitOptions& options, FitSink* sink,
                           FitSummary* summary) {
  const auto start = Clock::now();
  const int depth = CV_MAT_DEPTH(stream.Open(0)->type()), n = static_cast<int>(stream.size());
  const SampleDecoder decoder(depth, SampleSpace(options.encoding, options.fit_space));
  Model shape;
  shape.width = stream.width(), shape.height = stream.height();
  shape.channels = 3;
  shape.value_max = FullScale(depth);
  shape.linear_light = options.fit_space == FitSpace::kLinear && !options.encoding.IsLinear();
  shape.encoding = options.encoding;
  shape.learned = fit.tables;
  sink->Begin(shape);
  summary->nonfinite_samples = ProjectPass(stream, decoder, *fit.tables, options.quiet, sink);
  summary->seconds_fit = SecondsSince(start);
  // Residuals at the capture lights on the samples: their coefficients from the tables.
  Model sampled = shape;
  sampled.width = static_cast<int>(samples.pixels.size()), sampled.height = 1;
  sampled.Allocate();
  const LearnedTables& t = *fit.tables;
  const int k = t.planes;
  for (size_t s = 0; s < samples.pixels.size(); ++s) {
    const float* v = samples.Values(s);
    for (int q = 0; q < k; ++q) {
      double sum = 0;
      for (int c = 0; c < 3; ++c)
        for (int i = 0; i < n; ++i) {
          const size_t row = static_cast<size_t>(c) * n + i;
          sum += t.basis[row * k + q] * (v[i * 3 + c] - t.mean[row]);
        }
      sampled.coeffs[s * k + q] = static_cast<float>(sum);
    }
  }
  std::vector<size_t> identity(samples.pixels.size());
  for (size_t s = 0; s < identity.size(); ++s) identity[s] = s;
  ResidualStatistics(sampled, samples, lights, options, summary, &identity);
  if (summary->nonfinite_samples > 0)
    summary->warnings.push_back(std::to_string(summary->nonfinite_samples) +
                                " NaN/Inf input values were replaced by 0");
  summary->kind = t.kind;
  summary->learned_planes = k;
  summary->learned_grid = t.grid;
  summary->learned_sigma = t.sigma, summary->learned_ridge = t.ridge;
  summary->learned_cv_psnr = fit.cv_psnr, summary->learned_explained = fit.explained;
  summary->basis = Basis::kHsh4;  // The trend; summary->kind names the model.
  summary->factoring = Factoring::kRgb;
  summary->images = n;
  summary->width = shape.width, summary->height = shape.height;
  summary->value_max = shape.value_max;
}

FitSummary FitLearnedToSink(const std::vector<fs::path>& paths, const FitLights& lights,
                            const FitOptions& options, FitSink* sink) {
  const auto start = Clock::now();
  CheckLearnedOptions(lights, options);
  FitSummary summary;
  cv::Size size;
  int type;
  {
    auto reader = OpenRowReader(paths[0]);
    size = cv::Size(reader->width(), reader->height());
    type = reader->type();
  }
  const int cn = CV_MAT_CN(type), depth = CV_MAT_DEPTH(type), n = static_cast<int>(paths.size());
  if (cn != 3)
    throw InputError(paths[0].string(), "--basis " + options.basis + " needs colour photographs");
  BandStream stream(paths, size, type, kBandRows);
  const SampleDecoder decoder(depth, SampleSpace(options.encoding, options.fit_space));
  SampleSet samples;
  samples.Choose(size.width, size.height, options.sample_pixels, cn, n);
  GatherSamples(options, stream, {{&samples, &decoder}}, "fit: sampling for the learned basis",
                &summary);
  const LearnedFit fit = FitLearnedTables(samples, lights.directions, options.planes, options.basis);
  summary.seconds_select = SecondsSince(start);
  FitLearnedFromSamples(stream, samples, fit, lights, options, sink, &summary);
  summary.seconds_total = SecondsSince(start);
  return summary;
}

}  // namespace ptm
