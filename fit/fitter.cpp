#include "fit/fitter.h"

#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/error.h"
#include "capture/image_io.h"
#include "capture/progress.h"
#include "fit/accumulate.h"
#include "fit/factoring.h"
#include "fit/sample_set.h"
#include "fit/samples.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Decoded images are kept between passes when they fit in this budget (small captures);
// large captures are decoded again instead.
constexpr size_t kImageCacheBytes = 512u << 20;

struct Stream {
  const std::vector<fs::path>* paths = nullptr;
  cv::Size size;
  int type = 0;
  int batch = 4;
  bool cache = false;
  std::vector<cv::Mat> cached;

  // Calls visit(first_index, images) for consecutive batches of decoded images.
  template <typename Visit>
  void ForEachBatch(const std::string& label, bool quiet, Visit visit) {
    const size_t n = paths->size();
    Progress progress(label, static_cast<long>(n), quiet);
    for (size_t first = 0; first < n; first += batch) {
      const size_t count = std::min<size_t>(batch, n - first);
      std::vector<cv::Mat> images;
      if (cache && cached.size() == n) {
        images.assign(cached.begin() + first, cached.begin() + first + count);
      } else {
        images = DecodeBatch(*paths, first, count, size, type);
        if (cache) cached.insert(cached.end(), images.begin(), images.end());
      }
      visit(first, images);
      progress.Advance(static_cast<long>(count));
    }
  }
};

// One streaming pass: every image's samples times its pseudo-inverse column, added up.
long RunPass(Stream& stream, const PassSpec& spec, const LightSolve& solve, const SampleDecoder& decoder,
             SampleSet* gather, const std::string& label, bool quiet, Accumulators* acc) {
  const int terms = acc->terms, cn = acc->channels, width = stream.size.width;
  std::atomic<long> nonfinite{0};
  stream.ForEachBatch(label, quiet, [&](size_t first, const std::vector<cv::Mat>& images) {
    const int batch = static_cast<int>(images.size());
    std::vector<float> pinv_cols(static_cast<size_t>(batch) * terms);
    for (int b = 0; b < batch; ++b)
      for (int k = 0; k < terms; ++k) pinv_cols[b * terms + k] = static_cast<float>(solve.pinv(k, first + b));
    if (gather)
      for (int b = 0; b < batch; ++b) gather->Gather(images[b], static_cast<int>(first) + b, decoder);
    cv::parallel_for_(cv::Range(0, stream.size.height), [&](const cv::Range& range) {
      std::vector<float> buffer(static_cast<size_t>(batch) * width * cn);
      std::vector<const float*> rows(batch);
      long bad = 0;
      for (int r = range.start; r < range.end; ++r) {
        for (int b = 0; b < batch; ++b) {
          float* row = buffer.data() + static_cast<size_t>(b) * width * cn;
          bad += decoder.Row(images[b], r, row);
          rows[b] = row;
        }
        AccumulateRow(spec, rows, pinv_cols.data(), width, static_cast<size_t>(r) * width, acc);
      }
      nonfinite += bad;
    });
  });
  return nonfinite;
}

Basis ChooseBasis(const FitOptions& options, Stream& stream, const std::vector<Eigen::Vector3d>& lights,
                  const SampleDecoder& decoder, SampleSet* samples, FitSummary* summary) {
  Basis basis;
  if (options.basis != "auto") {
    if (!ParseBasis(options.basis, &basis))
      throw UsageError("unknown basis '" + options.basis + "' (auto, ptm, hsh4, hsh9, hsh16)");
    return basis;
  }
  stream.ForEachBatch("fit: sampling for basis choice", options.quiet,
                      [&](size_t first, const std::vector<cv::Mat>& images) {
                        for (size_t b = 0; b < images.size(); ++b)
                          samples->Gather(images[b], static_cast<int>(first + b), decoder);
                      });
  summary->scores = ScoreBases(*samples, lights, options);
  const BasisScore* best = nullptr;
  for (const BasisScore& s : summary->scores)
    if (s.eligible && (!best || s.loo_rmse < best->loo_rmse)) best = &s;
  if (!best) {
    // Nothing passes the guards: the smallest basis the lights can carry, regularised.
    for (Basis b : {Basis::kHsh4, Basis::kPtm, Basis::kHsh9, Basis::kHsh16})
      if (static_cast<int>(lights.size()) >= BasisTerms(b)) {
        summary->warnings.push_back("no basis passes the cross-validation guards; using " + BasisName(b));
        return b;
      }
    throw InputError(std::to_string(lights.size()) + " lights are too few for any basis (at least 4)");
  }
  return best->basis;
}

void FinishFactored(const FitOptions& options, const Accumulators& acc, Model* model) {
  const size_t pixels = model->Pixels();
  const int terms = model->Terms();
  for (size_t p = 0; p < pixels; ++p) {
    float* chroma = model->chroma.data() + p * 3;
    const float count = acc.chroma_count[p];
    const float* sum = acc.chroma_sum.data() + p * 3;
    if (count <= 0) {
      DefaultChroma(options.factoring, chroma);
    } else if (options.chroma_average) {
      for (int c = 0; c < 3; ++c) chroma[c] = sum[c] / count;
    } else {
      const float mean[3] = {sum[0] / count, sum[1] / count, sum[2] / count};
      float lum;
      if (!FactorColour(options.factoring, mean, &lum, chroma)) DefaultChroma(options.factoring, chroma);
    }
  }
  // Malzbender and length refits are linear in the colour, so the per-channel accumulators
  // give the refitted luminance coefficients exactly: a = sum_c (P C_c) chroma_c / |chroma|^2.
  if (!acc.rgb.empty()) {
    for (size_t p = 0; p < pixels; ++p) {
      const float* chroma = model->chroma.data() + p * 3;
      const float n2 = chroma[0] * chroma[0] + chroma[1] * chroma[1] + chroma[2] * chroma[2];
      const float* a = acc.rgb.data() + p * 3 * terms;
      float* out = model->coeffs.data() + p * terms;
      for (int k = 0; k < terms; ++k)
        out[k] = n2 > 0 ? (a[k] * chroma[0] + a[terms + k] * chroma[1] + a[2 * terms + k] * chroma[2]) / n2 : 0;
    }
  }
}
}  // namespace

FitSummary FitModel(const std::vector<fs::path>& paths, const std::vector<Eigen::Vector3d>& lights,
                    const FitOptions& options, Model* model) {
  const auto start = Clock::now();
  if (paths.empty()) throw InputError("no images to fit");
  if (paths.size() != lights.size())
    throw InputError(std::to_string(paths.size()) + " images but " + std::to_string(lights.size()) + " lights");
  if (options.threads > 0) cv::setNumThreads(options.threads);
  FitSummary summary;
  const cv::Mat first = ReadImage(paths[0]);
  Stream stream;
  stream.paths = &paths;
  stream.size = first.size();
  stream.type = first.type();
  stream.batch = std::max(1, options.batch);
  // Only worth it when the images are read twice (basis selection, the plane refit).
  const bool two_passes = options.basis == "auto" || (options.factoring == Factoring::kPlane && options.refit);
  stream.cache = two_passes && first.total() * first.elemSize() * paths.size() <= kImageCacheBytes;
  const int cn = first.channels();
  if (options.factoring != Factoring::kRgb && cn != 3)
    throw InputError(paths[0].string(), "the " + FactoringName(options.factoring) +
                                            " factoring needs colour images (use --factoring rgb)");
  const SampleDecoder decoder(first.depth(), options.linear_light && first.depth() != CV_32F);
  SampleSet samples;
  samples.Choose(first.cols, first.rows, options.sample_pixels, cn, static_cast<int>(paths.size()));

  const Basis basis = ChooseBasis(options, stream, lights, decoder, &samples, &summary);
  summary.seconds_select = Since(start);
  summary.solve = SolveLights(basis, lights, options.solve);
  if (!summary.solve.warning.empty()) summary.warnings.push_back(summary.solve.warning);

  *model = Model();
  model->width = first.cols;
  model->height = first.rows;
  model->basis = basis;
  model->factoring = options.factoring;
  model->channels = cn;
  model->value_max = FullScale(first.depth());
  model->linear_light = options.linear_light && first.depth() != CV_32F;
  model->Allocate();

  const bool factored = options.factoring != Factoring::kRgb;
  const bool linear_refit = factored && options.refit && options.factoring != Factoring::kPlane;
  Accumulators acc;
  acc.terms = model->Terms();
  acc.channels = cn;
  PassSpec spec;
  spec.factoring = options.factoring;
  spec.chroma_average = options.chroma_average;
  spec.rgb = !factored || linear_refit;
  spec.lum = factored && !options.refit;
  spec.chroma = factored;
  if (spec.rgb) acc.rgb.assign(model->Pixels() * cn * acc.terms, 0.0f);
  if (factored) {
    acc.lum.swap(model->coeffs);  // The luminance accumulates straight into the model.
    acc.chroma_sum.assign(model->Pixels() * 3, 0.0f);
    acc.chroma_count.assign(model->Pixels(), 0.0f);
  }
  const auto fit_start = Clock::now();
  SampleSet* gather = options.basis == "auto" ? nullptr : &samples;
  summary.nonfinite_samples = RunPass(stream, spec, summary.solve, decoder, gather, "fit", options.quiet, &acc);
  if (!factored) {
    model->coeffs.swap(acc.rgb);
  } else {
    acc.lum.swap(model->coeffs);
    FinishFactored(options, acc, model);
    acc.rgb = {};
    if (options.factoring == Factoring::kPlane && options.refit) {
      // The plane refit is piecewise, not linear: a second pass with the averaged chroma.
      PassSpec refit;
      refit.factoring = Factoring::kPlane;
      refit.lum = true;
      refit.refit_chroma = &model->chroma;
      std::fill(model->coeffs.begin(), model->coeffs.end(), 0.0f);
      acc.lum.swap(model->coeffs);
      RunPass(stream, refit, summary.solve, decoder, nullptr, "fit: plane refit", options.quiet, &acc);
      acc.lum.swap(model->coeffs);
    }
  }
  summary.seconds_fit = Since(fit_start);
  if (summary.nonfinite_samples > 0)
    summary.warnings.push_back(std::to_string(summary.nonfinite_samples) + " NaN/Inf input values were replaced by 0");
  ResidualStatistics(*model, samples, lights, &summary);
  summary.basis = basis;
  summary.factoring = options.factoring;
  summary.images = static_cast<int>(paths.size());
  summary.width = model->width;
  summary.height = model->height;
  summary.value_max = model->value_max;
  summary.seconds_total = Since(start);
  return summary;
}

}  // namespace ptm
