// Per-pixel fitting: streams the photographs band by band, all images in lockstep, once (plus a
// sampling pass for automatic basis choice, and a second pass for the plane factoring's
// refit), accumulating every pixel's coefficients as a product with the light matrix's
// pseudo-inverse. Memory holds a few rows of each photograph, never a whole one, and the model
// or only what the sink keeps (fit/fit_sink.h). The sampling pass decodes the photographs
// once: the passes after it replay the decoded bands from a scratch file (fit/band_stream.h).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "fit/light_solve.h"
#include "fit/model.h"

namespace ptm {

struct FitOptions {
  std::string basis = "auto";        // auto (cross-validated) | ptm | hsh4 | hsh9 | hsh16.
  Factoring factoring = Factoring::kRgb;  // rgb | malzbender | length | plane.
  bool chroma_average = true;        // Chroma = mean of per-image chroma (the report); else the chroma of the mean colour.
  bool refit = true;                 // Refit each sample's luminance against the averaged chroma (the report).
  bool linear_light = false;         // Decode sRGB to linear light before fitting (8/16-bit photos).
  bool censor_clipped = true;        // Treat samples at full scale as "at least" (rgb factoring, 8/16-bit).
  int censor_iterations = 3;         // EM iterations of the censored refit.
  LightSolveOptions solve;           // Conditioning guard.
  int sample_pixels = 20000;         // Pixels sampled for cross-validation and residual statistics.
  int min_extra_lights = 3;          // Auto selection needs at least terms + this many lights.
  int threads = 0;                   // 0: all hardware threads.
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
  double seconds_total = 0, seconds_select = 0, seconds_fit = 0;
};

class FitSink;  // fit/fit_sink.h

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

}  // namespace ptm
