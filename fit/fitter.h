// Per-pixel fitting: streams the photographs band by band, all images in lockstep, once (plus a
// sampling pass for automatic basis choice, and a second pass for the plane factoring's
// refit), accumulating every pixel's coefficients as a product with the light matrix's
// pseudo-inverse. Memory holds a few rows of each photograph, never a whole one, and the model
// or only what the sink keeps (model/fit_sink.h). The sampling pass decodes the photographs
// once: the passes after it replay the decoded bands from a scratch file (fit/band_stream.h).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "fit/lamps.h"
#include "fit/samples.h"
#include "model/light_solve.h"
#include "model/model.h"

namespace ptm {

// Where each image's flash power is estimated from (fit/power.h).
enum class PowerSource {
  kNone,       // Every image at power 1 (or the powers FitLights carries).
  kObject,     // The object itself against the model, iterated, robust.
  kReference,  // A grey or white flat region the user marks (FitOptions::power.reference).
  kSpheres,    // The diffuse part of the capture's spheres (manual captures).
  kAuto,       // The spheres when they tell at least half the images, else the object.
};

struct PowerOptions {
  PowerSource source = PowerSource::kNone;
  cv::Rect reference;                 // Reference region (pixels); empty: none.
  std::vector<Eigen::Vector3d> spheres;  // Spheres as (cx, cy, r) pixels; estimated as a check too.
  int iterations = 8;                 // Object estimate: refits against the model at most.
  int max_samples = 4096;             // Pixels sampled in the reference region and on each sphere.
};

struct FitOptions {
  std::string basis = "auto";        // auto (cross-validated) | ptm | hsh4 | hsh9 | hsh16 | rbf | bilinear (learned).
  int planes = 27;                   // The learned kinds' K: PCA coefficients per pixel.
  bool allow_learned = false;        // auto may choose a learned kind (the output can hold one: .exr).
  Factoring factoring = Factoring::kRgb;  // rgb | malzbender | length | plane.
  bool chroma_average = true;        // Chroma = mean of per-image chroma (the report); else the chroma of the mean colour.
  bool refit = true;                 // Refit each sample's luminance against the averaged chroma (the report).
  FitSpace fit_space = FitSpace::kCode;  // Least squares in the photos' code values, or in linear light.
  // How the photographs encode light (the capture's, capture/encoding.h). Lamp falloff, flash
  // powers and their estimates work in linear light decoded with it. The default takes the
  // values as light: callers with photographs say how they are encoded.
  Encoding encoding = Encoding::Linear("assumed: the values are light");
  bool censor_clipped = true;        // Treat samples at full scale as "at least" (rgb factoring, 8/16-bit).
  int censor_iterations = 3;         // EM iterations of the censored refit.
  LightSolveOptions solve;           // Conditioning guard.
  int sample_pixels = 20000;         // Pixels sampled for cross-validation and residual statistics.
  int min_extra_lights = 3;          // Auto selection needs at least terms + this many lights.
  int threads = 0;                   // 0: all hardware threads.
  double tile_tolerance_deg = 0.5;  // Near lamps: largest direction error of a tile's shared light matrix.
  PowerOptions power;                // Flash power estimation.
  // Near lamps are checked against these distant lights (fit/lamp_check.h) and refused
  // (NumericalError) when they predict the photographs worse; null: not checked.
  const FitLights* distant_lights = nullptr;
  // Per image, its validity mask (capture/valid_mask.h; "" for none), or empty: every pixel of
  // every photograph is valid. Invalid samples are left out of the fit, the basis choice, the
  // power estimates and the residuals; a pixel that cannot carry the basis is fitted with a
  // lower order of it or left empty (fit/masked_pixel.h), and the model records its coverage.
  std::vector<std::filesystem::path> valid_masks;
  bool replay_decoded = true;        // The fit replays the sampling pass's decoded capture (scratch file) instead of decoding again.
  std::string scratch_dir;           // Where that decoded capture is kept ("": the system's temporary folder).
  bool quiet = false;                // No progress on stderr.
};

struct BasisScore {
  Basis basis = Basis::kPtm;
  bool eligible = false;
  std::string reason;                // Why not eligible (too few lights, ill-conditioned).
  double loo_rmse = 0;               // Leave-one-out RMS error, normalised units.
  double condition = 0;
};

// One estimate of every image's power, normalised to a geometric mean of 1.
struct PowerEstimate {
  PowerSource source = PowerSource::kNone;
  std::vector<double> power;         // Per image; NaN where this source cannot tell.
  std::vector<double> uncertainty;   // Per image: relative standard error of the median (robust).
  std::vector<std::string> notes;    // Per image: why it has none (a clipping reference); else empty.
  double rms_log_difference = 0;     // Against the estimate used (after one global gain).
  int iterations = 0;                // Object estimate: refits run.
};

// Near lamps against distant lights on the sampled pixels (fit/lamp_check.h).
struct LampCheck {
  bool ran = false;
  Basis basis = Basis::kHsh9;
  double near_rms = 0;     // Leave-one-out RMS error in the photographs' values (normalised).
  double distant_rms = 0;  // The same with the distant lights.
  long samples = 0;        // Pixels compared (those every image saw).
  double margin = 0.02;    // The near lamps are refused above distant_rms * (1 + margin).
  bool Refused() const { return ran && near_rms > distant_rms * (1 + margin); }
  std::string Describe()
      const;  // "held-out error 3.1 levels with the lamps, 2.2 with distant lights".
};

// One candidate of auto among every kind.
struct KindScore {
  std::string kind;            // "rbf", "bilinear", "ptm", "hsh4", ...
  double folded_psnr_db = 0;   // Mean held-out PSNR over the stratified folds, on the samples.
  int floats_per_pixel = 0;    // The model's size: K planes, or 3 x the basis' terms.
  double seconds = 0;          // Its scoring (a learned kind's: cross-validation and PCA).
  int partitions = 1;          // Partitions of the lights into folds its score is the mean of.
};

struct FitSummary {
  Basis basis = Basis::kPtm;
  Factoring factoring = Factoring::kRgb;
  int images = 0;
  int width = 0, height = 0;
  double value_max = 255;
  LightSolve solve;                  // Condition number, singular values, regularisation.
  std::vector<BasisScore> scores;    // Cross-validation, when the basis was chosen automatically.
  std::vector<std::string> warnings;
  long nonfinite_samples = 0;        // NaN/Inf input values replaced by 0.
  // Residuals of the final model at the capture lights over the sampled pixels (normalised).
  double residual_rms = 0, residual_p99 = 0, residual_max = 0;
  long residual_samples = 0;
  double seconds_total = 0, seconds_select = 0, seconds_fit = 0, seconds_power = 0;
  // Near lamps: the tiles that share a light matrix, and the bound on their direction error.
  int tile_px = 0, tiles = 0;
  double tile_error_deg = 0, max_tile_condition = 0;
  std::vector<double> power;             // The powers fitted with (empty: all 1).
  PowerSource power_source = PowerSource::kNone;
  std::vector<PowerEstimate> power_estimates;  // Every source that could tell.
  std::string power_note;  // Why an estimate was not applied (no jitter beyond its uncertainty).
  // With validity masks: pixels every image saw, pixels fitted on fewer samples at the basis'
  // order, at a lower order, and left empty.
  long pixels_full = 0, pixels_masked = 0, pixels_reduced = 0, pixels_empty = 0;
  LampCheck lamp_check;  // When options.distant_lights was given.
  // A learned kind ("rbf", "bilinear"; empty for the polynomial bases, named by `basis`): its
  // planes, the interpolator's cross-validated pair (rbf: width and ridge; bilinear: grid and
  // smoothness in learned_ridge), their folded held-out PSNR (dB) on the samples, and the share
  // of the samples' variance the planes hold.
  std::string kind;
  int learned_planes = 0, learned_grid = 0;
  double learned_sigma = 0, learned_ridge = 0, learned_cv_psnr = 0, learned_explained = 0;
  std::string Kind() const { return kind.empty() ? BasisName(basis) : kind; }
  // auto among every kind: each candidate's mean held-out PSNR (dB) over the stratified folds
  // of the lights, on the samples; empty when the learned kinds were not candidates.
  std::vector<KindScore> kind_scores;
  // The learned kind against the best polynomial, fold by fold: folds scored and folds it won.
  int learned_folds = 0, learned_folds_won = 0;
};

std::string PowerSourceName(PowerSource source);  // "none", "object", "reference", "spheres".

class FitSink;  // model/fit_sink.h

// Fits `model` to the images (all the same size and type; lights in the object frame, one per
// image). Throws InputError for unreadable or mismatched images and too few lights,
// NumericalError when the lights cannot support any basis.
FitSummary FitModel(const std::vector<std::filesystem::path>& images,
                    const std::vector<Eigen::Vector3d>& lights_in_object, const FitOptions& options,
                    Model* model);

// The same fit, its coefficients handed to `sink` band by band instead of held as a Model.
FitSummary FitToSink(const std::vector<std::filesystem::path>& images,
                     const std::vector<Eigen::Vector3d>& lights_in_object, const FitOptions& options,
                     FitSink* sink);

// Fits with lamps that may be near and flash powers that may differ (fit/lamps.h): samples are
// divided by their irradiance and fitted at their own direction, in tiles of one light matrix;
// options.power picks how the powers are estimated first (replacing lights.power).
FitSummary FitToSink(const std::vector<std::filesystem::path>& images, const FitLights& lights,
                     const FitOptions& options, FitSink* sink);
FitSummary FitModel(const std::vector<std::filesystem::path>& images, const FitLights& lights,
                    const FitOptions& options, Model* model);

}  // namespace ptm
