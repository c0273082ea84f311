// ptm fit capture.json|LIGHTS.lp -o OUT.{exr,ptm,rti}: the per-pixel fit.
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/fit_input.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "fit/convert_sink.h"
#include "fit/evaluate.h"
#include "fit/exr_sink.h"
#include "fit/fitter.h"
#include "fit/ptm_sink.h"
#include "fit/rti_sink.h"

namespace ptm {
namespace {

struct FitCommandOptions {
  std::string input;                 // capture.json or .lp
  std::string images_dir;            // Where .lp image names are looked up by basename.
  std::string output;                // Model path; its extension picks the format.
  std::string format = "rgb";        // .ptm layout: rgb (measures best, docs/accuracy.md) | lrgb (half the size).
  std::string factoring;             // Empty: the format's default.
  bool no_refit = false;             // Use each sample's own factored luminance.
  bool no_chroma_average = false;    // Chroma of the mean colour instead of the mean chroma.
  std::string report;                // fit.json path.
  int holdout = 0;                   // Leave-k-out check for the report.
  bool fail_ill_conditioned = false; // Exit 3 instead of regularising.
  FitOptions fit;
};

// Resolves the format's constraints: .ptm is the PTM basis, LRGB needs a luminance
// factoring; .rti is HSH per channel.
void ApplyFormat(FitCommandOptions& o, PtmFormat* ptm_format) {
  const std::string ext = LowerExtension(o.output);
  if (ext != ".exr" && ext != ".ptm" && ext != ".rti")
    throw UsageError("-o " + o.output + ": the extension must be .exr (native), .ptm or .rti");
  if (o.format != "lrgb" && o.format != "rgb") throw UsageError("--format must be lrgb or rgb");
  *ptm_format = o.format == "rgb" ? PtmFormat::kRgb : PtmFormat::kLrgb;
  std::string factoring = o.factoring;
  if (factoring.empty()) factoring = ext == ".ptm" && o.format == "lrgb" ? "malzbender" : "rgb";
  if (!ParseFactoring(factoring, &o.fit.factoring))
    throw UsageError("--factoring must be rgb, malzbender, length or plane, not '" + factoring + "'");
  if (ext == ".ptm") {
    if (o.fit.basis != "auto" && o.fit.basis != "ptm") throw UsageError(".ptm files hold the ptm basis only");
    o.fit.basis = "ptm";
    const bool lum = o.fit.factoring == Factoring::kMalzbender || o.fit.factoring == Factoring::kLength;
    if (*ptm_format == PtmFormat::kLrgb && !lum)
      throw UsageError("an LRGB .ptm needs --factoring malzbender or length (or use --format rgb)");
    if (*ptm_format == PtmFormat::kRgb && lum)
      throw UsageError("an RGB .ptm is per channel: use --factoring rgb or plane (converted), or --format lrgb");
  }
  if (ext == ".rti") {
    if (o.fit.basis == "ptm") throw UsageError(".rti files hold HSH bases (hsh4, hsh9, hsh16)");
    if (o.fit.factoring != Factoring::kRgb && o.fit.factoring != Factoring::kPlane)
      throw UsageError(".rti files are per channel: use --factoring rgb");
  }
  if (o.fit.linear_light && ext != ".exr")
    throw UsageError("--linear models are stored natively only (.exr): PTM and RTI viewers treat "
                     "coefficients as display values");
  o.fit.refit = !o.no_refit;
  o.fit.chroma_average = !o.no_chroma_average;
  o.fit.solve.fail_if_ill_conditioned = o.fail_ill_conditioned;
  o.fit.quiet = cli::QuietRequested();
}

nlohmann::json ReportJson(const FitSummary& s, const FitCommandOptions& o, const HoldoutResult* holdout,
                          double write_seconds) {
  using nlohmann::json;
  json j;
  j["format"] = "ptmkit-fit-report";
  j["format_version"] = 1;
  j["input"] = o.input;
  j["output"] = o.output;
  j["basis"] = BasisName(s.basis);
  j["factoring"] = FactoringName(s.factoring);
  j["refit"] = o.fit.refit;
  j["chroma_average"] = o.fit.chroma_average;
  j["linear_light"] = o.fit.linear_light;
  j["censor_clipped"] = o.fit.censor_clipped;
  j["images"] = s.images;
  j["width"] = s.width;
  j["height"] = s.height;
  j["light_matrix"] = {{"condition_number", s.solve.condition},
                       {"singular_values", std::vector<double>(s.solve.singular_values.data(),
                                                               s.solve.singular_values.data() + s.solve.singular_values.size())},
                       {"regularisation_lambda", s.solve.lambda}};
  j["residual"] = {{"rms", s.residual_rms}, {"p99", s.residual_p99}, {"max", s.residual_max},
                   {"rms_levels", s.residual_rms * 255}, {"samples", s.residual_samples},
                   {"unit", "normalised (1 = full scale); rms_levels in 8-bit levels"}};
  json scores = json::array();
  for (const BasisScore& b : s.scores)
    scores.push_back({{"basis", BasisName(b.basis)}, {"eligible", b.eligible}, {"loo_rmse", b.loo_rmse},
                      {"condition_number", b.condition}, {"reason", b.reason}});
  j["basis_selection"] = scores;
  j["warnings"] = s.warnings;
  j["nonfinite_samples"] = s.nonfinite_samples;
  j["seconds"] = {{"total", s.seconds_total}, {"basis_selection", s.seconds_select}, {"fit", s.seconds_fit},
                  {"write", write_seconds}};
  if (holdout) j["holdout"] = {{"lights", holdout->held_out}, {"psnr_db", holdout->psnr_db}};
  return j;
}

void Run(FitCommandOptions& o) {
  PtmFormat ptm_format;
  ApplyFormat(o, &ptm_format);
  const FitInput input = LoadFitInput(o.input, o.images_dir);
  const std::string ext = LowerExtension(o.output);
  // Every format streams: the fit's bands go to a sink that keeps only what its file needs
  // (PtmSink, RtiSink: a scratch file; ExrSink: the output's scanlines), never the float model.
  // A plane-factored fit for .ptm or .rti is converted to per-channel band by band.
  // Scratch files go beside the output, on the disk chosen for the result: in the output's
  // folder, or the nearest folder above it that exists (the output's is created only when
  // there is something to write: by ExrSink::Begin, or before the other formats' Write).
  std::error_code ec;
  std::filesystem::path scratch_dir = std::filesystem::absolute(o.output, ec).parent_path();
  while (!std::filesystem::is_directory(scratch_dir, ec) && scratch_dir.has_relative_path())
    scratch_dir = scratch_dir.parent_path();
  PtmSink ptm_sink(ptm_format, scratch_dir);
  RtiSink rti_sink(scratch_dir);
  o.fit.scratch_dir = scratch_dir.string();  // The decoded capture of the sampling pass, too.
  ExrSink exr_sink(o.output);
  FitSink* sink = &exr_sink;
  if (ext == ".ptm") sink = &ptm_sink;
  if (ext == ".rti") sink = &rti_sink;
  const bool convert = ext != ".exr" && o.fit.factoring == Factoring::kPlane;
  RgbConvertingSink converting(sink, input.lights_in_object);
  FitSummary summary;
  try {
    summary = FitToSink(input.images, input.lights_in_object, o.fit, convert ? &converting : sink);
  } catch (const NumericalError& e) {
    throw NumericalError(o.input + ": " + e.what());  // Name the capture whose lights fail.
  }
  for (const std::string& w : summary.warnings) std::fprintf(stderr, "fit: warning: %s\n", w.c_str());
  if (convert && !cli::QuietRequested())
    std::fprintf(stderr, "fit: plane-factored model converted to a per-channel %s fit for %s\n",
                 BasisName(summary.basis).c_str(), o.output.c_str());
  if (ext == ".ptm" && summary.width % 4 != 0)
    std::fprintf(stderr, "fit: warning: width %d is not a multiple of 4, which RTIViewer needs for .ptm files\n",
                 summary.width);
  EnsureDirectory(std::filesystem::path(o.output).parent_path());
  const auto write_start = std::chrono::steady_clock::now();
  if (ext == ".ptm") ptm_sink.Write(o.output);
  else if (ext == ".rti") rti_sink.Write(o.output);
  else exr_sink.Finish();
  // (An .exr's scanlines are written during the fit; this is only the closing of the file.)
  const double write_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();
  std::unique_ptr<HoldoutResult> holdout;
  if (o.holdout > 0) {
    // A check, not the product: when the lights left cannot carry the basis, the model stands
    // and the report says why there is no held-out PSNR.
    try {
      holdout = std::make_unique<HoldoutResult>(
          LeaveOutCheck(input.images, input.lights_in_object, o.fit, summary.basis, o.holdout));
    } catch (const Error& e) {
      summary.warnings.push_back("leave-" + std::to_string(o.holdout) + "-out check skipped: " + e.what());
      std::fprintf(stderr, "fit: warning: %s\n", summary.warnings.back().c_str());
    }
  }
  if (!o.report.empty()) WriteFileAtomic(o.report, ReportJson(summary, o, holdout.get(), write_seconds).dump(2) + "\n");
  if (!cli::QuietRequested()) {
    std::fprintf(stderr, "fit: %s: %d images %dx%d, basis %s, factoring %s, condition %.3g, residual rms %.2f levels, %s\n",
                 o.output.c_str(), summary.images, summary.width, summary.height, BasisName(summary.basis).c_str(),
                 FactoringName(summary.factoring).c_str(), summary.solve.condition, summary.residual_rms * 255,
                 cli::FormatSeconds(summary.seconds_total).c_str());
    if (holdout) std::fprintf(stderr, "fit: leave-%d-out PSNR %.2f dB\n", o.holdout, holdout->psnr_db);
  }
}

}  // namespace

void AddFitCommand(CLI::App& app) {
  auto o = std::make_shared<FitCommandOptions>();
  CLI::App* cmd = app.add_subcommand("fit", "Fit a relightable model to a capture");
  cmd->add_option("input", o->input, "capture.json, or an .lp light-position file")->required();
  cmd->add_option("-o,--output", o->output, "Model: .exr (native, any basis/factoring), .ptm or .rti (HSH)")->required();
  cmd->add_option("--images", o->images_dir, "Folder where .lp image names are found by basename");
  cmd->add_option("--basis", o->fit.basis, "auto (cross-validated) | ptm | hsh4 | hsh9 | hsh16")->capture_default_str();
  cmd->add_option("--factoring", o->factoring,
                  "rgb | malzbender | length | plane (default: malzbender for LRGB .ptm, else rgb)");
  cmd->add_option("--format", o->format, ".ptm layout: rgb (per channel, most accurate) | lrgb (half the size)")
      ->capture_default_str();
  cmd->add_flag("--no-refit", o->no_refit, "Fit each sample's own factored luminance (skip the report's refit)");
  cmd->add_flag("--no-chroma-average", o->no_chroma_average, "Chroma of the mean colour, not the mean of per-image chroma");
  cmd->add_flag("--linear", o->fit.linear_light, "Fit in linear light (decode sRGB first); renders re-encode");
  cmd->add_flag("!--no-censor", o->fit.censor_clipped,
                "Fit clipped samples as measured values instead of as censored (at least full scale)");
  cmd->add_option("--max-condition", o->fit.solve.max_condition, "Regularise the light matrix above this condition number")->capture_default_str();
  cmd->add_flag("--fail-ill-conditioned", o->fail_ill_conditioned, "Exit 3 instead of regularising an ill-conditioned light matrix");
  cmd->add_option("--report", o->report, "Write a JSON report (conditioning, residuals, timings, selection)");
  cmd->add_option("--holdout", o->holdout, "Leave-k-out check: PSNR at k lights left out of a second fit (in the report)");
  cmd->add_option("--threads", o->fit.threads, "Threads (0: all cores)")->capture_default_str();
  cmd->add_flag("!--decode-twice", o->fit.replay_decoded,
                "With --basis auto, decode the photographs again for the fit instead of replaying the sampling "
                "pass's decoded capture from a scratch file beside the output (less disk traffic)");
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
