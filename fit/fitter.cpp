#include "fit/fitter.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <new>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/row_reader.h"
#include "capture/valid_mask.h"
#include "fit/accumulate.h"
#include "fit/band_stream.h"
#include "fit/gather_samples.h"
#include "fit/lamp_check.h"
#include "fit/learned_fit.h"
#include "fit/mask_bands.h"
#include "fit/masked_pixel.h"
#include "fit/power.h"
#include "fit/sample_set.h"
#include "fit/samples.h"
#include "fit/tile_pass.h"
#include "model/factoring.h"
#include "model/fit_sink.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
using Clock = std::chrono::steady_clock;

// Rows decoded per band: enough to amortise the per-band synchronisation, few enough that a
// band's accumulators stay in cache.
constexpr int kBandRows = 16;

}  // namespace

// Gathers the samples image by image, one decoder per thread at a time, recording the decoded
// bands so that the fit's passes replay them instead of decoding the photographs a second time
// (BandStream::RecordImage). Without a scratch file (none can be made, or the disk fills) the
// fit decodes them again, with a warning.
// Each set gathers through its own decoder (the grid in the fit space, the power estimates'
// regions in linear light).
void GatherSamples(const FitOptions& options, BandStream& stream, const std::vector<GatherTarget>& sets,
                   const std::string& label, FitSummary* summary) {
  const char* again = "; the fit decodes the photographs again";
  bool record = options.replay_decoded;
  try {
    if (record)
      stream.StartRecording(options.scratch_dir.empty() ? fs::temp_directory_path() : fs::path(options.scratch_dir));
  } catch (const InputError& e) {
    record = false;
    summary->warnings.push_back(std::string("no scratch file for the decoded capture (") + e.what() + ")" + again);
  }
  const int n = static_cast<int>(stream.size());
  Progress progress(label, n, options.quiet);
  std::vector<std::string> errors(n);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      try {
        // The samples a validity mask leaves out become NaN (the mask read whole, one at a time).
        const fs::path mask = options.valid_masks.empty() ? fs::path() : options.valid_masks[i];
        const cv::Mat valid = mask.empty()
                                  ? cv::Mat()
                                  : ReadValidMask(mask, cv::Size(stream.width(), stream.height()));
        stream.RecordImage(i, [&](int row0, int rows, const cv::Mat& band) {
          for (const GatherTarget& set : sets) {
            set.first->GatherBand(band, row0, rows, stream.width(), i, *set.second);
            if (!valid.empty()) set.first->MarkInvalid(i, valid.rowRange(row0, row0 + rows), row0);
          }
        });
      } catch (const InputError& e) {
        errors[i] = e.what();
      }
      progress.Advance();
    }
  });
  for (const std::string& e : errors)
    if (!e.empty()) throw InputError(e);
  std::string reason;
  if (record && !stream.FinishRecording(&reason))
    summary->warnings.push_back("the decoded capture could not be kept (" + reason + ")" + again);
}

namespace {

// What a pass does with each band's accumulators: begin(row0, rows) before the band's rows are
// accumulated (from this thread), row(r) once band row r's are complete (worker threads, any
// order), end(row0, rows) after all of them (this thread).
// A pixel some image did not see, fitted alone: what replaces the shared fit's values.
struct PixelOverride {
  int x = 0;
  MaskedPixel what;
  float coeffs[3 * kMaxTerms];  // Model layout.
  float chroma[3];
};

struct BandHooks {
  std::function<void(int, int)> begin;
  std::function<void(int, const std::vector<PixelOverride>&)> row;
  std::function<void(int, int)> end;
};

// Validity masks in a pass: their bands, and the fit of the pixels they leave samples out of.
struct MaskPass {
  MaskBands* bands = nullptr;
  const MaskedPixelFit* fit = nullptr;
  const FitLights* lights = nullptr;
};

// The pixels of band row r (image row y) that some image did not see, each fitted alone on the
// samples it has. `value(i, x, c)` is image i's sample of pixel x, channel c (RGB), as the
// pass accumulated it (divided by its irradiance with tiles).
template <typename Value>
void FitMaskedRow(const MaskPass& m, int slot, int r, int y, int n, int width, int cn,
                  const TileSolve& uniform, const TileCache* tiles, const SampleSpace& space,
                  const Censor& censor, Value value, std::vector<PixelOverride>* out) {
  std::vector<const uint8_t*> mask(n);
  bool any_mask = false;
  for (int i = 0; i < n; ++i) any_mask |= (mask[i] = m.bands->Row(i, slot, r)) != nullptr;
  if (!any_mask) return;
  std::vector<uint8_t> valid(n);
  std::vector<float> samples(static_cast<size_t>(n) * 3), levels(n);
  const cv::Size size = tiles ? tiles->tiles().size() : cv::Size(width, 0);
  for (int x = 0; x < width; ++x) {
    bool all = true;
    for (int i = 0; i < n; ++i) all &= (valid[i] = !mask[i] || mask[i][x] != 0) != 0;
    if (all) continue;
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < cn; ++c) samples[static_cast<size_t>(i) * cn + c] = value(i, x, c);
    const float* level = nullptr;
    if (tiles && censor.on) {  // The clip level of each sample, divided as the sample was.
      for (int i = 0; i < n; ++i) {
        float inv;
        InverseIrradianceRow(*m.lights, i, y, x, x + 1, size, &inv);
        levels[i] = censor.level * (space.Proportional() ? inv : space.ToFit(inv));
      }
      level = levels.data();
    }
    const float* design = tiles ? tiles->At(x / tiles->tiles().tile_px(), y).design_cols.data()
                                : uniform.design_cols.data();
    PixelOverride o;
    o.x = x;
    o.what =
        m.fit->Fit(samples.data(), cn, valid.data(), design, level, censor.on, o.coeffs, o.chroma);
    out->push_back(o);
  }
}

// One pass over the images: band b's rows are accumulated while band b + 1 decodes, all in
// one parallel loop per band (the decoders of the next band and the rows of this one are
// independent tasks), so there is one synchronisation per band and no core waits for the
// other's decoding between phases. Samples for `gather` are taken as each band decodes.
// `uniform`: the light matrix of every pixel (its columns scaled by the powers); with `tiles`,
// near lamps instead: each tile's, and every sample divided by its irradiance.
// With `masks`, the pixels some image did not see are fitted alone and handed to hooks.row as
// overrides of the shared fit's values.
long RunPass(BandStream& stream, const PassSpec& spec, const TileSolve& uniform, TileCache* tiles,
             const SampleSpace& space, const SampleDecoder& decoder, const Censor& censor,
             GatherTarget gather, const MaskPass* masks, const std::string& label, bool quiet,
             Accumulators* acc, const BandHooks& hooks) {
  const int n = static_cast<int>(stream.size()), cn = acc->channels;
  const int width = stream.width(), height = stream.height(), band_rows = stream.band_rows();
  const int bands = (height + band_rows - 1) / band_rows;
  const std::vector<float>& pinv_cols = uniform.pinv_cols;
  const std::vector<float>& design = uniform.design_cols;
  std::atomic<long> nonfinite{0};
  // Every image's samples of one pixel row: one buffer per thread, reused for every row (a
  // buffer per band row would be 12 MB of fresh pages for a 30-image 2048-wide capture).
  const size_t row_floats = static_cast<size_t>(n) * width * cn;
  // 8-bit photographs in their own values, per channel: converted chunk by chunk inside the
  // products (AccumulateRowU8), never as whole rows of floats.
  const bool direct_u8 = spec.interleaved && spec.rgb && !spec.lum && !spec.chroma && decoder.IsPlain8Bit() && !tiles;
  auto rows_of = [&](int b) { return std::min(band_rows, height - b * band_rows); };
  std::vector<std::string> errors(n);
  // Band b of every mask into slot b % 2, before the images' band b decodes (their samples'
  // gathering reads them).
  auto read_masks = [&](int b) {
    if (!masks) return;
    cv::parallel_for_(cv::Range(0, masks->bands->count()), [&](const cv::Range& r) {
      for (int u = r.start; u < r.end; ++u) masks->bands->Read(u, rows_of(b), b % 2);
    });
  };
  auto decode = [&](int i, int b) {  // Image i's band b into slot b % 2, and its samples.
    try {
      stream.ReadImage(i, rows_of(b), b % 2);
      if (gather.first) {
        gather.first->GatherBand(stream.band(i, b % 2), b * band_rows, rows_of(b), width, i, *gather.second);
        if (const uint8_t* m = masks ? masks->bands->Row(i, b % 2, 0) : nullptr)
          gather.first->MarkInvalid(i, cv::Mat(rows_of(b), width, CV_8U, const_cast<uint8_t*>(m)),
                                    b * band_rows);
      }
    } catch (const InputError& e) {
      errors[i] = e.what();
    }
  };
  auto check = [&] {
    for (const std::string& e : errors)
      if (!e.empty()) throw InputError(e);
  };
  Progress progress(label, height, quiet);
  stream.Begin();
  if (masks) masks->bands->Begin();
  read_masks(0);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) decode(i, 0);
  });
  check();
  for (int b = 0; b < bands; ++b) {
    const int row0 = b * band_rows, rows = rows_of(b), slot = b % 2;
    const int decodes = b + 1 < bands ? n : 0;
    if (decodes) read_masks(b + 1);
    acc->Zero(rows);
    if (tiles) tiles->Prepare(row0, rows);
    hooks.begin(row0, rows);
    cv::parallel_for_(cv::Range(0, decodes + rows), [&](const cv::Range& range) {
      std::vector<const float*> row_ptrs(n);
      std::vector<float*> tiled_rows(n);
      std::vector<const uint8_t*> byte_ptrs(n);
      std::vector<PixelOverride> overrides;
      thread_local std::vector<float> buffer, brightest;
      if (!direct_u8 && buffer.size() < row_floats) buffer.resize(row_floats);
      const size_t row_values = static_cast<size_t>(width) * cn;
      long bad = 0;
      for (int t = range.start; t < range.end; ++t) {
        if (t < decodes) {
          decode(t, b + 1);
          continue;
        }
        const int r = t - decodes;
        if (censor.on) brightest.assign(row_values, 0.0f);
        overrides.clear();
        // Image i's sample of pixel x, channel c (RGB), as this row accumulated it.
        auto value = [&](int i, int x, int c) -> float {
          const int j = cn == 3 ? 2 - c : c;  // Interleaved rows are in the images' order (BGR).
          if (direct_u8) return static_cast<float>(byte_ptrs[i][x * cn + j]) / 255.0f;
          return spec.interleaved ? tiled_rows[i][x * cn + j]
                                  : tiled_rows[i][static_cast<size_t>(c) * width + x];
        };
        auto fit_masked = [&] {
          if (masks)
            FitMaskedRow(*masks, slot, r, row0 + r, n, width, cn, uniform, tiles, space, censor,
                         value, &overrides);
        };
        SampleRows samples;
        if (direct_u8) {
          for (int i = 0; i < n; ++i) byte_ptrs[i] = stream.band(i, slot).ptr<uint8_t>(r);
          AccumulateRowU8(byte_ptrs, pinv_cols.data(), r, censor.on ? brightest.data() : nullptr, acc);
          samples.bytes = &byte_ptrs;
        } else {
          for (int i = 0; i < n; ++i) {
            float* row = buffer.data() + i * row_values;
            bad += spec.interleaved ? decoder.RowInterleaved(stream.band(i, slot), r, row)
                                    : decoder.RowPlanar(stream.band(i, slot), r, row);
            if (censor.on) BrightestOf(row, row_values, brightest.data());
            row_ptrs[i] = tiled_rows[i] = row;
          }
          if (tiles) {
            AccumulateTiledRow(spec, *tiles, censor, space, tiled_rows, brightest.data(), r, row0 + r, acc);
            fit_masked();
            hooks.row(r, overrides);
            continue;
          }
          AccumulateRow(spec, row_ptrs, pinv_cols.data(), r, static_cast<size_t>(row0 + r) * width, acc);
          samples.floats = &row_ptrs;
        }
        if (censor.on)
          CensorClippedRow(samples, brightest.data(), design.data(), pinv_cols.data(), censor.level,
                           censor.iterations, r, spec.interleaved, acc);
        fit_masked();
        hooks.row(r, overrides);
      }
      nonfinite += bad;
    });
    check();
    hooks.end(row0, rows);
    progress.Advance(rows);
  }
  stream.End();
  if (masks) masks->bands->End();
  return nonfinite;
}

// The basis the options name, or with "auto" the cross-validated best on the samples.
Basis ChooseBasis(const FitOptions& options, const FitLights& lights, const SampleSet& samples,
                  FitSummary* summary) {
  Basis basis;
  if (options.basis != "auto") {
    if (!ParseBasis(options.basis, &basis))
      throw UsageError("unknown basis '" + options.basis + "' (auto, ptm, hsh4, hsh9, hsh16)");
    return basis;
  }
  summary->scores = ScoreBases(samples, lights, options);
  const BasisScore* best = nullptr;
  for (const BasisScore& s : summary->scores)
    if (s.eligible && (!best || s.loo_rmse < best->loo_rmse)) best = &s;
  if (best) return best->basis;
  // Nothing passes the guards: the smallest basis the lights can carry, regularised.
  for (Basis b : {Basis::kHsh4, Basis::kPtm, Basis::kHsh9, Basis::kHsh16})
    if (static_cast<int>(lights.size()) >= BasisTerms(b)) {
      summary->warnings.push_back("no basis passes the cross-validation guards; using " + BasisName(b));
      return b;
    }
  throw InputError(std::to_string(lights.size()) + " lights are too few for any basis (at least 4)");
}

// Band row `row` of factored accumulators into a row of the model (`coeffs`: width x terms,
// null when no luminance accumulators are in use; `chroma`: width x 3): chroma from the sums, then the luminance: for malzbender/length with
// refit from the per-channel accumulators, linear in the colour:
// a = sum_c (P C_c) chroma_c / |chroma|^2.
void FinishFactoredRow(const FitOptions& options, const Accumulators& acc, int row, int terms, float* coeffs,
                       float* chroma_row) {
  const int w = acc.width;
  const float* sum = acc.chroma_sum.data() + static_cast<size_t>(row) * 3 * w;
  const float* count = acc.chroma_count.data() + static_cast<size_t>(row) * w;
  const float* rgb = acc.rgb.empty() ? nullptr : acc.rgb.data() + static_cast<size_t>(row) * 3 * terms * w;
  const float* lum = acc.lum.empty() ? nullptr : acc.lum.data() + static_cast<size_t>(row) * terms * w;
  for (int x = 0; x < w; ++x) {
    float* chroma = chroma_row + static_cast<size_t>(x) * 3;
    const float n = count[x];
    const float s[3] = {sum[x], sum[w + x], sum[2 * w + x]};
    if (n <= 0) {
      DefaultChroma(options.factoring, chroma);
    } else if (options.chroma_average) {
      for (int c = 0; c < 3; ++c) chroma[c] = s[c] / n;
    } else {
      const float mean[3] = {s[0] / n, s[1] / n, s[2] / n};
      float l;
      if (!FactorColour(options.factoring, mean, &l, chroma)) DefaultChroma(options.factoring, chroma);
    }
    if (!coeffs) continue;
    float* out = coeffs + static_cast<size_t>(x) * terms;
    if (rgb) {
      const float n2 = chroma[0] * chroma[0] + chroma[1] * chroma[1] + chroma[2] * chroma[2];
      for (int k = 0; k < terms; ++k) {
        const float a0 = rgb[static_cast<size_t>(k) * w + x], a1 = rgb[static_cast<size_t>(terms + k) * w + x];
        const float a2 = rgb[static_cast<size_t>(2 * terms + k) * w + x];
        out[k] = n2 > 0 ? (a0 * chroma[0] + a1 * chroma[1] + a2 * chroma[2]) / n2 : 0;
      }
    } else if (lum) {
      for (int k = 0; k < terms; ++k) out[k] = lum[static_cast<size_t>(k) * w + x];
    }
  }
}

Model ModelShape(cv::Size size, int type, Basis basis, const FitOptions& options) {
  // (A fit in linear light of photographs that are linear is a fit in their code values.)
  Model shape;
  shape.width = size.width;
  shape.height = size.height;
  shape.basis = basis;
  shape.factoring = options.factoring;
  shape.channels = CV_MAT_CN(type);
  shape.value_max = FullScale(CV_MAT_DEPTH(type));
  shape.linear_light = options.fit_space == FitSpace::kLinear && !options.encoding.IsLinear();
  shape.encoding = options.encoding;
  shape.has_coverage = std::any_of(options.valid_masks.begin(), options.valid_masks.end(),
                                   [](const fs::path& m) { return !m.empty(); });
  return shape;
}

// The final model at the sampled pixels only, kept as the bands go by, for the residual
// statistics: a model one row high whose pixel i is sample i.
class SampleModel {
 public:
  SampleModel(const Model& shape, const SampleSet& samples) : samples_(&samples), model_(shape) {
    model_.width = static_cast<int>(samples.pixels.size());
    model_.height = 1;
    model_.Allocate();
    pixels_.resize(samples.pixels.size());
    for (size_t i = 0; i < pixels_.size(); ++i) pixels_[i] = i;
  }
  // Copies the samples that lie in the band (whose pixels start at row0 * image width).
  void Capture(const float* coeffs, const float* chroma, int row0, int rows, int image_width) {
    const size_t begin = static_cast<size_t>(row0) * image_width, end = begin + static_cast<size_t>(rows) * image_width;
    const size_t per_pixel = model_.FloatsPerPixel();
    const std::vector<size_t>& pixels = samples_->pixels;  // Sorted.
    for (size_t i = std::lower_bound(pixels.begin(), pixels.end(), begin) - pixels.begin();
         i < pixels.size() && pixels[i] < end; ++i) {
      const size_t p = pixels[i];
      std::copy_n(coeffs + (p - begin) * per_pixel, per_pixel, model_.coeffs.data() + i * per_pixel);
      if (chroma) std::copy_n(chroma + (p - begin) * 3, 3, model_.chroma.data() + i * 3);
    }
  }
  const Model& model() const { return model_; }
  // Sample i is pixel i of model().
  const std::vector<size_t>& pixels() const { return pixels_; }

 private:
  const SampleSet* samples_;
  Model model_;
  std::vector<size_t> pixels_;
};
}  // namespace

FitSummary FitToSink(const std::vector<fs::path>& paths, const FitLights& given, const FitOptions& options,
                     FitSink* sink) {
  const auto start = Clock::now();
  if (paths.empty()) throw InputError("no images to fit");
  if (paths.size() != given.size())
    throw InputError(std::to_string(paths.size()) + " images but " + std::to_string(given.size()) + " lights");
  std::vector<std::string> names;
  for (const fs::path& p : paths) names.push_back(p.string());
  given.Check(names);
  if (options.threads > 0) cv::setNumThreads(options.threads);
  if (IsLearnedKind(options.basis)) return FitLearnedToSink(paths, given, options, sink);
  FitSummary summary;
  // The first image's header fixes the size and type every image must have.
  cv::Size size;
  int type;
  {
    auto reader = OpenRowReader(paths[0]);
    size = cv::Size(reader->width(), reader->height());
    type = reader->type();
  }
  summary.width = size.width;
  summary.height = size.height;
  const int cn = CV_MAT_CN(type), depth = CV_MAT_DEPTH(type);
  if (options.factoring != Factoring::kRgb && cn != 3)
    throw InputError(paths[0].string(), "the " + FactoringName(options.factoring) +
                                            " factoring needs colour images (use --factoring rgb)");
  BandStream stream(paths, size, type, kBandRows);
  // Samples in the fit space; linear light for the power estimates' regions (and for passes
  // that divide by irradiance in linear light, below).
  const SampleSpace space(options.encoding, options.fit_space);
  const SampleDecoder decoder(depth, space), light_decoder(depth, space, true);
  const int n = static_cast<int>(paths.size());
  SampleSet samples;
  samples.Choose(size.width, size.height, options.sample_pixels, cn, n);
  FitLights lights = given;

  // Pixels sampled on a first pass: for basis selection and for the power estimates.
  const bool estimate_power = options.power.source != PowerSource::kNone;
  PowerSamples first;
  first.grid = &samples;
  if (estimate_power && !options.power.reference.empty())
    first.region.ChooseRegion(size.width, size.height, options.power.reference, options.power.max_samples, cn, n);
  if (estimate_power)
    for (const Eigen::Vector3d& sphere : options.power.spheres) {
      first.discs.emplace_back();
      first.discs.back().ChooseDisc(size.width, size.height, sphere, options.power.max_samples, cn, n);
    }
  if (estimate_power && !options.power.reference.empty() && first.region.pixels.empty())
    throw InputError(paths[0].string(), "the reference region " + std::to_string(options.power.reference.width) + "x" +
                                            std::to_string(options.power.reference.height) + " at (" +
                                            std::to_string(options.power.reference.x) + ", " +
                                            std::to_string(options.power.reference.y) + ") holds no pixel of the image");
  if (options.power.source == PowerSource::kSpheres && options.power.spheres.empty())
    throw InputError("no spheres to estimate the flash power from (give them in the manifest)");
  const bool check_lamps = options.distant_lights && lights.Near();
  const bool sample_first = options.basis == "auto" || estimate_power || check_lamps;
  if (sample_first) {
    std::vector<GatherTarget> sets = {{&samples, &decoder}, {&first.region, &light_decoder}};
    for (SampleSet& disc : first.discs) sets.emplace_back(&disc, &light_decoder);
    GatherSamples(options, stream, sets,
                  estimate_power ? "fit: sampling for basis and power" : "fit: sampling for basis choice", &summary);
  }
  Basis basis;
  // The power estimates are physics: the grid in linear light too.
  SampleSet light_grid;
  if (estimate_power && !space.Proportional()) {
    light_grid = samples.InLight(space);
    first.grid = &light_grid;
  }
  if (estimate_power) {
    // The powers are estimated against a model, and the model chosen with the powers: the
    // basis named (or chosen at the powers given) first, and again with the basis chosen at
    // the estimated powers when that differs.
    const Basis estimated_with = ChooseBasis(options, lights, samples, &summary);
    FitSummary scratch;
    lights.power = EstimatePowers(paths, options, lights, estimated_with, first, &scratch);
    basis = ChooseBasis(options, lights, samples, &summary);
    if (basis != estimated_with) {
      scratch = FitSummary();
      lights.power = EstimatePowers(paths, options, lights, basis, first, &scratch);
    }
    for (std::string& w : scratch.warnings) summary.warnings.push_back(std::move(w));
    summary.power = scratch.power;
    summary.power_source = scratch.power_source;
    summary.power_estimates = scratch.power_estimates;
    summary.seconds_power = scratch.seconds_power;
    summary.power_note = scratch.power_note;
  } else {
    LearnedFit learned;
    if (options.basis == "auto" && options.allow_learned && !check_lamps &&
        ChooseLearned(options, lights, samples, cn, options.censor_clipped && depth != CV_32F,
                      &summary, &learned)) {
      summary.seconds_select = SecondsSince(start);
      FitLearnedFromSamples(stream, samples, learned, lights, options, sink, &summary);
      summary.seconds_total = SecondsSince(start);
      return summary;
    }
    basis = ChooseBasis(options, lights, samples, &summary);
    summary.power = lights.power;
  }
  if (check_lamps) {
    summary.lamp_check = CheckLamps(samples, lights, *options.distant_lights, basis, options);
    if (summary.lamp_check.Refused())
      throw NumericalError(
          "the near lamps do not explain the photographs: " + summary.lamp_check.Describe() +
          ". Fit without the lamps' positions, or give --no-lamp-check to keep them");
  }
  summary.seconds_select = SecondsSince(start);
  // One light matrix for every pixel (with powers, its columns divided by them and its rows
  // multiplied, so samples enter as they are), or near lamps: one per tile (this one is the
  // centre point's, for the report). Powers in a fit space that is not light cannot be folded
  // into the matrix: that pass divides each sample in linear light, as near lamps do, in one
  // tile.
  const bool divide_samples = lights.Near() || (!lights.power.empty() && !space.Proportional());
  TileSolve uniform = SolveTile(basis, lights.directions, options.solve);
  summary.solve = uniform.solve;
  if (!summary.solve.warning.empty() && lights.Uniform()) summary.warnings.push_back(summary.solve.warning);
  const int terms_of_basis = BasisTerms(basis);
  if (!divide_samples && !lights.power.empty())
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < terms_of_basis; ++k) {
        uniform.pinv_cols[i * terms_of_basis + k] /= static_cast<float>(lights.Power(i));
        uniform.design_cols[i * terms_of_basis + k] *= static_cast<float>(lights.Power(i));
      }
  std::unique_ptr<LightTiles> light_tiles;
  std::unique_ptr<TileCache> tile_cache;
  if (divide_samples) {
    light_tiles = std::make_unique<LightTiles>(lights, size, options.tile_tolerance_deg);
    tile_cache = std::make_unique<TileCache>(lights, *light_tiles, basis, options.solve);
  }
  if (lights.Near()) {
    summary.tile_px = light_tiles->tile_px();
    summary.tiles = light_tiles->cols() * light_tiles->rows();
    summary.tile_error_deg = light_tiles->max_error_deg();
  }
  // Passes that divide samples in linear light decode them to light first.
  const SampleDecoder& pass_decoder = divide_samples && !space.Proportional() ? light_decoder : decoder;
  const Model shape = ModelShape(size, type, basis, options);
  try {
    sink->Begin(shape);
  } catch (const std::bad_alloc&) {
    throw InputError(paths[0].string(), "a " + std::to_string(size.width) + "x" + std::to_string(size.height) + " " +
                                            BasisName(basis) + " model needs " +
                                            std::to_string(shape.Pixels() * shape.FloatsPerPixel() * 4 >> 20) +
                                            " MiB, more than can be allocated");
  }

  const bool factored = options.factoring != Factoring::kRgb;
  const bool plane_refit = options.factoring == Factoring::kPlane && options.refit;
  Accumulators acc;
  acc.terms = shape.Terms();
  acc.channels = cn;
  acc.width = size.width;
  PassSpec spec;
  spec.factoring = options.factoring;
  spec.chroma_average = options.chroma_average;
  spec.rgb = !factored || (options.refit && options.factoring != Factoring::kPlane);
  spec.lum = factored && !options.refit;
  spec.chroma = factored;
  spec.interleaved = !factored;  // Per-channel: no deinterleaving (accumulate.h).
  acc.use_rgb = spec.rgb, acc.use_lum = spec.lum, acc.use_chroma = spec.chroma;
  acc.zero_rgb = !spec.interleaved;
  const auto fit_start = Clock::now();
  const GatherTarget gather = sample_first ? GatherTarget{} : GatherTarget{&samples, &decoder};
  const int terms = shape.Terms();
  const size_t per_pixel = shape.FloatsPerPixel(), w = static_cast<size_t>(size.width);
  Censor censor;
  censor.on = options.censor_clipped && !factored && depth != CV_32F;
  censor.iterations = options.censor_iterations;
  // The plane refit needs every pixel's chroma in its second pass: held here, not in the sink.
  FloatBuffer plane_chroma(plane_refit ? shape.Pixels() * 3 : 0);
  SampleModel sampled(shape, samples);
  // Validity masks: their bands, the lone fits of the pixels they touch, what became of those.
  std::unique_ptr<MaskBands> mask_bands;
  std::unique_ptr<MaskedPixelFit> masked_fit;
  MaskPass mask_pass;
  std::atomic<long> pixels_masked{0}, pixels_reduced{0}, pixels_empty{0};
  if (shape.has_coverage) {
    mask_bands = std::make_unique<MaskBands>(options.valid_masks, size, kBandRows);
    masked_fit = std::make_unique<MaskedPixelFit>(basis, n, options);
    mask_pass = MaskPass{mask_bands.get(), masked_fit.get(), &lights};
  }
  const MaskPass* masks = shape.has_coverage ? &mask_pass : nullptr;
  // The lone fits replace the shared fit's values of their pixels (after its layout change).
  auto apply = [&](const std::vector<PixelOverride>& overrides, float* row_coeffs,
                   float* row_chroma, float* row_coverage, bool count) {
    if (row_coverage) std::fill_n(row_coverage, w, 1.0f);
    for (const PixelOverride& o : overrides) {
      if (row_coeffs) std::copy_n(o.coeffs, per_pixel, row_coeffs + o.x * per_pixel);
      if (row_chroma) std::copy_n(o.chroma, 3, row_chroma + o.x * 3);
      if (row_coverage)
        row_coverage[o.x] = o.what.terms > 0 ? static_cast<float>(o.what.valid) / n : 0.0f;
      if (!count) continue;
      ++pixels_masked;
      if (o.what.terms == 0)
        ++pixels_empty;
      else if (o.what.terms < terms)
        ++pixels_reduced;
    }
  };
  // The plane refit's first pass yields chroma only (no luminance accumulators in use).
  float* coeffs = nullptr;
  float* chroma = nullptr;
  float* coverage = nullptr;
  int band_row0 = 0;
  BandHooks hooks;
  hooks.begin = [&](int row0, int rows) {
    band_row0 = row0;
    coeffs = plane_refit ? nullptr : sink->Coeffs(row0, rows);
    chroma = plane_refit ? plane_chroma.data() + row0 * w * 3 : factored ? sink->Chroma(row0, rows) : nullptr;
    coverage = plane_refit || !shape.has_coverage ? nullptr : sink->Coverage(row0, rows);
  };
  hooks.row = [&](int r, const std::vector<PixelOverride>& overrides) {
    float* row_coeffs = coeffs ? coeffs + r * w * per_pixel : nullptr;
    if (factored)
      FinishFactoredRow(options, acc, r, terms, row_coeffs, chroma + r * w * 3);
    else
      InterleavedToPixelLayout(acc.rgb.data() + r * per_pixel * w, cn, terms, size.width,
                               row_coeffs);
    apply(overrides, row_coeffs, factored ? chroma + r * w * 3 : nullptr,
          coverage ? coverage + r * w : nullptr, !plane_refit);
    if (!plane_refit) sink->CommitRow(band_row0, r);
  };
  hooks.end = [&](int row0, int rows) {
    if (plane_refit) return;
    sampled.Capture(coeffs, chroma, row0, rows, size.width);
    sink->Commit(row0, rows);
  };
  summary.nonfinite_samples = RunPass(stream, spec, uniform, tile_cache.get(), space, pass_decoder,
                                      censor, gather, masks, "fit", options.quiet, &acc, hooks);
  if (plane_refit) {
    // The plane refit is piecewise, not linear in the colour: a second pass with the chroma.
    PassSpec refit;
    refit.factoring = Factoring::kPlane;
    refit.lum = true;
    refit.refit_chroma = plane_chroma.data();
    acc.use_rgb = acc.use_chroma = false;
    acc.use_lum = true;
    BandHooks second;
    second.begin = [&](int row0, int rows) {
      band_row0 = row0;
      coeffs = sink->Coeffs(row0, rows);
      chroma = sink->Chroma(row0, rows);
      coverage = shape.has_coverage ? sink->Coverage(row0, rows) : nullptr;
    };
    second.row = [&](int r, const std::vector<PixelOverride>& overrides) {
      ToPixelLayout(acc.lum.data() + r * per_pixel * w, static_cast<int>(per_pixel), size.width,
                    coeffs + r * w * per_pixel);
      std::copy_n(plane_chroma.data() + (band_row0 + r) * w * 3, w * 3, chroma + r * w * 3);
      apply(overrides, coeffs + r * w * per_pixel, chroma + r * w * 3,
            coverage ? coverage + r * w : nullptr, true);
      sink->CommitRow(band_row0, r);
    };
    second.end = [&](int row0, int rows) {
      sampled.Capture(coeffs, chroma, row0, rows, size.width);
      sink->Commit(row0, rows);
    };
    RunPass(stream, refit, uniform, tile_cache.get(), space, pass_decoder, Censor{}, GatherTarget{},
            masks, "fit: plane refit", options.quiet, &acc, second);
  }
  summary.pixels_masked = pixels_masked, summary.pixels_reduced = pixels_reduced,
  summary.pixels_empty = pixels_empty;
  summary.pixels_full = static_cast<long>(shape.Pixels()) - pixels_masked;
  if (pixels_empty > 0)
    summary.warnings.push_back(
        std::to_string(pixels_empty.load()) + " pixels no photograph saw enough of are empty " +
        "in the model (fewer than " + std::to_string(kMinValidSamples) + " valid samples)");
  summary.seconds_fit = SecondsSince(fit_start);
  if (summary.nonfinite_samples > 0)
    summary.warnings.push_back(std::to_string(summary.nonfinite_samples) + " NaN/Inf input values were replaced by 0");
  if (tile_cache) {
    summary.max_tile_condition = tile_cache->max_condition();
    if (tile_cache->regularised() > 0)
      summary.warnings.push_back(std::to_string(tile_cache->regularised()) + " of " + std::to_string(summary.tiles) +
                                 " tiles' light matrices are ill-conditioned (condition number up to " +
                                 std::to_string(summary.max_tile_condition) + "): regularised");
  }
  ResidualStatistics(sampled.model(), samples, lights, options, &summary, &sampled.pixels());
  summary.basis = basis;
  summary.factoring = options.factoring;
  summary.images = static_cast<int>(paths.size());
  summary.value_max = shape.value_max;
  summary.seconds_total = SecondsSince(start);
  return summary;
}

FitSummary FitToSink(const std::vector<fs::path>& paths, const std::vector<Eigen::Vector3d>& lights,
                     const FitOptions& options, FitSink* sink) {
  FitLights fit_lights;
  fit_lights.directions = lights;
  return FitToSink(paths, fit_lights, options, sink);
}

FitSummary FitModel(const std::vector<fs::path>& paths, const FitLights& lights, const FitOptions& options,
                    Model* model) {
  ModelSink sink(model);
  return FitToSink(paths, lights, options, &sink);
}

FitSummary FitModel(const std::vector<fs::path>& paths, const std::vector<Eigen::Vector3d>& lights,
                    const FitOptions& options, Model* model) {
  ModelSink sink(model);
  return FitToSink(paths, lights, options, &sink);
}

std::string PowerSourceName(PowerSource source) {
  switch (source) {
    case PowerSource::kObject: return "object";
    case PowerSource::kReference: return "reference";
    case PowerSource::kSpheres: return "spheres";
    case PowerSource::kAuto: return "auto";
    default: return "none";
  }
}

}  // namespace ptm
