// ptm fit capture.json|LIGHTS.lp -o OUT.{exr,ptm,rti}: the per-pixel fit.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/fit_input.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/row_reader.h"
#include "capture/valid_mask.h"
#include "fit/evaluate.h"
#include "fit/fitter.h"
#include "fit/lamps.h"
#include "fit/learned_fit.h"
#include "model/basis.h"
#include "model/compact_model.h"
#include "model/convert_sink.h"
#include "model/exr_sink.h"
#include "model/ptm_sink.h"
#include "model/rti_sink.h"

namespace ptm {
namespace {

struct FitCommandOptions {
  std::string input;                 // capture.json or .lp
  std::string images_dir;            // Where .lp image names are looked up by basename.
  std::string output;                // Model path; its extension picks the format.
  std::string format = "rgb";        // .ptm layout: rgb (measures best, docs/accuracy.md) | lrgb (half the size).
  std::string factoring;             // Empty: the format's default.
  bool no_refit = false;             // Use each sample's own factored luminance.
  bool no_learned = false;           // auto chooses among the polynomial bases only.
  bool no_chroma_average = false;    // Chroma of the mean colour instead of the mean chroma.
  std::string report;                // fit.json path.
  int holdout = 0;                   // Leave-k-out check for the report.
  bool fail_ill_conditioned = false; // Exit 3 instead of regularising.
  std::string power = "auto";        // auto | object | reference | spheres | none.
  bool no_power_normalise = false;   // The same as --power none.
  std::string reference;             // "x,y,w,h": a flat grey or white card for the powers.
  double dome_diameter = 0;          // Lamps at this diameter (image widths) for lights without a position.
  double surface_height = 0;         // The surface's height (px) above the positions' plane.
  std::string fit_space = "code";    // code (the photographs' values) | linear (light).
  bool linear = false;               // The same as --fit-space linear.
  bool no_lamp_check =
      false;  // Keep near lamps even where distant lights predict the photographs better.
  std::string encoding;              // Overrides what the manifest or the files say: srgb | linear | gamma G.
  CompactWriteOptions compact;       // .json: the learned kinds' compact 8-bit form.
  FitOptions fit;
};

// What the fit is given: the manifest's lights and positions, a dome's positions for the rest,
// and the power options resolved ("auto": from the reference region when one is marked, else
// from the object when some lamp is near, else none).
FitLights ResolveLights(const FitInput& input, FitCommandOptions& o, cv::Size size) {
  FitLights lights;
  lights.directions = input.lights_in_object;
  lights.positions = input.positions_in_object;
  lights.surface_height_px = o.surface_height;
  lights.power = input.powers;  // Known powers (a calibrated dome): used unless --power estimates them.
  if (o.dome_diameter > 0) {
    // relight's convention: a dome of this diameter, as a ratio of the image width, centred on
    // the object plane's centre point. A lamp is where the light's ray meets the dome: the ray
    // from the one sphere that measured it, or from the centre point.
    const double radius = o.dome_diameter * size.width / 2;
    Eigen::Vector3d from = Eigen::Vector3d::Zero();
    if (input.spheres.size() == 1) from = PlanePoint(input.spheres[0].x(), input.spheres[0].y(), size);
    if (from.norm() >= radius) throw UsageError("--dome-diameter: the sphere lies outside a dome that small");
    PlaceLampsOnDome(radius, from, &lights);
  }
  int without = 0;
  for (const auto& p : lights.positions) without += !p;
  if (lights.Near() && without > 0)
    std::fprintf(stderr, "fit: warning: %d of %zu images have no lamp position (one sphere or none saw them): "
                 "they are fitted as distant lights\n", without, lights.size());
  if (o.no_power_normalise) o.power = "none", lights.power.clear();
  PowerOptions& p = o.fit.power;
  if (!o.reference.empty()) p.reference = cli::ParseRegion(o.reference, "--reference");
  p.spheres = input.spheres;
  // A near lamp, or spheres in the frame, is a flash capture (by hand or in a dome).
  if (o.power == "auto" && !lights.power.empty())
    p.source = PowerSource::kNone;  // The manifest's.
  else if (o.power == "auto")
    p.source = !p.reference.empty()                     ? PowerSource::kReference
               : lights.Near() || !p.spheres.empty()    ? PowerSource::kAuto
                                                         : PowerSource::kNone;
  else if (o.power == "object") p.source = PowerSource::kObject;
  else if (o.power == "reference") p.source = PowerSource::kReference;
  else if (o.power == "spheres") p.source = PowerSource::kSpheres;
  else if (o.power == "none") p.source = PowerSource::kNone;
  else throw UsageError("--power must be auto, object, reference, spheres or none, not '" + o.power + "'");
  if (p.source == PowerSource::kReference && p.reference.empty())
    throw UsageError("--power reference needs --reference x,y,width,height");
  if (p.source == PowerSource::kSpheres && p.spheres.empty())
    throw UsageError("--power spheres needs spheres in the manifest (a manual capture; run `ptm lights`)");
  return lights;
}

// Resolves the format's constraints: .ptm is the PTM basis, LRGB needs a luminance
// factoring; .rti is HSH per channel.
void ApplyFormat(FitCommandOptions& o, PtmFormat* ptm_format) {
  const std::string ext = LowerExtension(o.output);
  if (ext != ".exr" && ext != ".ptm" && ext != ".rti" && ext != ".json")
    throw UsageError("-o " + o.output + ": the extension must be .exr (native), .ptm, .rti or .json (compact, learned kinds)");
  if (o.format != "lrgb" && o.format != "rgb") throw UsageError("--format must be lrgb or rgb");
  *ptm_format = o.format == "rgb" ? PtmFormat::kRgb : PtmFormat::kLrgb;
  Basis named_basis;
  const bool learned = IsLearnedKind(o.fit.basis);
  if (o.fit.basis != "auto" && !learned && !ParseBasis(o.fit.basis, &named_basis))
    throw UsageError("--basis must be auto, ptm, hsh4, hsh9, hsh16, rbf or bilinear, not '" + o.fit.basis + "'");
  o.fit.allow_learned = ext == ".exr" && !o.no_learned;  // Learned kinds only where the file can hold them.
  if (learned && ext != ".exr" && ext != ".json")
    throw UsageError("-o " + o.output + ": a learned model (--basis " + o.fit.basis +
                     ") is stored natively (.exr) or compact (.json); .ptm and .rti hold the PTM and HSH bases");
  if (ext == ".json" && !learned)
    throw UsageError("-o " + o.output + ": the compact .json form holds the learned kinds only (--basis rbf or bilinear)");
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
  if (o.linear) o.fit_space = "linear";
  if (!ParseFitSpace(o.fit_space, &o.fit.fit_space))
    throw UsageError("--fit-space must be code or linear, not '" + o.fit_space + "'");
  // PTM and RTI viewers take coefficients as display values: a linear-light fit for them is
  // converted (the per-channel model of its own encoded reconstruction at the capture's
  // lights), which an LRGB .ptm's one luminance cannot hold.
  if (o.fit.fit_space == FitSpace::kLinear && ext == ".ptm" && *ptm_format == PtmFormat::kLrgb)
    throw UsageError(
        "--fit-space linear for a .ptm needs --format rgb (the conversion to display values is "
        "per channel)");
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
  j["basis"] = s.Kind();
  if (s.kind == "bilinear")
    j["learned"] = {{"kind", s.kind}, {"planes", s.learned_planes}, {"grid", s.learned_grid},
                    {"smoothness", s.learned_ridge}, {"cv_psnr_db", s.learned_cv_psnr},
                    {"explained_variance", s.learned_explained},
                    {"what", "PCA of the RGB responses; mean and eigen-responses interpolated bilinearly on a "
                             "grid x grid grid of the light's equidistant projection, nodes by least squares "
                             "with a thin-plate smoothness; grid and smoothness by stratified folds"}};
  else if (!s.kind.empty())
    j["learned"] = {{"kind", s.kind}, {"planes", s.learned_planes}, {"sigma_rad", s.learned_sigma},
                    {"ridge", s.learned_ridge}, {"cv_psnr_db", s.learned_cv_psnr},
                    {"explained_variance", s.learned_explained},
                    {"what", "PCA of the RGB responses; mean and eigen-responses interpolated by a Gaussian "
                             "RBF of the light angle with an HSH-4 trend; sigma and ridge by stratified folds"}};
  j["factoring"] = FactoringName(s.factoring);
  j["refit"] = o.fit.refit;
  j["chroma_average"] = o.fit.chroma_average;
  j["fit_space"] = FitSpaceName(o.fit.fit_space);
  j["linear_light"] = o.fit.fit_space == FitSpace::kLinear;
  j["encoding"] = {{"name", o.fit.encoding.Name()}, {"source", o.fit.encoding.source}};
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
  if (!s.kind_scores.empty()) {
    json kinds = json::array();
    for (const KindScore& k : s.kind_scores)
      kinds.push_back({{"kind", k.kind}, {"folded_psnr_db", k.folded_psnr_db},
                       {"floats_per_pixel", k.floats_per_pixel}, {"seconds", k.seconds},
                       {"partitions", k.partitions}});
    char margin[16];
    std::snprintf(margin, sizeof(margin), "%g", kRaceMarginDb);
    j["kind_selection"] = {
        {"scores", kinds},
        {"chosen", s.Kind()},
        {"learned_folds_won", s.learned_folds_won},
        {"folds", s.learned_folds},
        {"what",
         std::string("mean held-out PSNR over stratified folds of the lights (hull layers, "
                     "then azimuth), on the sampled pixels; every kind within ") + margin +
         " dB of the best on the first partition of the lights into folds is scored on " +
         std::to_string(kPartitions) + " partitions (partitions: how many its score "
         "averages); the best learned kind is chosen when it scores best of all, else the "
         "polynomial basis_selection's choice; floats_per_pixel the model's size, seconds "
         "the candidate's scoring"}};
  }
  j["warnings"] = s.warnings;
  j["nonfinite_samples"] = s.nonfinite_samples;
  j["seconds"] = {{"total", s.seconds_total}, {"basis_selection", s.seconds_select}, {"fit", s.seconds_fit},
                  {"write", write_seconds}};
  if (holdout) j["holdout"] = {{"lights", holdout->held_out}, {"psnr_db", holdout->psnr_db}};
  if (s.lamp_check.ran)
    j["lamp_check"] = {
        {"basis", BasisName(s.lamp_check.basis)},
        {"near_rms_levels", s.lamp_check.near_rms * 255},
        {"distant_rms_levels", s.lamp_check.distant_rms * 255},
        {"pixels", s.lamp_check.samples},
        {"margin", s.lamp_check.margin},
        {"what",
         "leave-one-out error in the photographs' values, near lamps against distant lights"}};
  if (!o.fit.valid_masks.empty())
    j["coverage"] = {
        {"pixels", static_cast<long>(s.width) * s.height},
        {"seen_by_every_image", s.pixels_full},
        {"fitted_on_fewer_images", s.pixels_masked - s.pixels_empty},
        {"at_a_lower_order", s.pixels_reduced},
        {"empty", s.pixels_empty},
        {"note",
         "validity masks: a pixel some images did not see is fitted on the samples it has, at a "
         "lower order of the basis when they cannot carry it, or left empty (coverage 0 in the "
         "native model; zero coefficients in a .ptm or .rti)"}};
  if (s.tile_px > 0)
    j["near_lamps"] = {{"tile_px", s.tile_px}, {"tiles", s.tiles}, {"tile_tolerance_deg", o.fit.tile_tolerance_deg},
                       {"direction_error_bound_deg", s.tile_error_deg},
                       {"max_tile_condition_number", s.max_tile_condition},
                       {"assumes", "every pixel at the object plane (height 0 in the positions' frame) unless "
                                   "--surface-height says otherwise; falloff 1/r^2 normalised at the plane's "
                                   "point under the image centre"}};
  const bool given = s.power_source == PowerSource::kNone && !s.power.empty();
  json power = {{"source", given ? "manifest" : PowerSourceName(s.power_source)},
                {"normalised", s.power_source != PowerSource::kNone || given}};
  if (!s.power_note.empty()) power["note"] = s.power_note;
  if (!s.power.empty()) {
    power["per_image"] = s.power;
    double lo = s.power[0], hi = s.power[0], sum2 = 0;
    for (double p : s.power) lo = std::min(lo, p), hi = std::max(hi, p), sum2 += std::log(p) * std::log(p);
    power["min"] = lo;
    power["max"] = hi;
    power["rms_log"] = std::sqrt(sum2 / s.power.size());
  }
  json estimates = json::array();
  for (const PowerEstimate& e : s.power_estimates) {
    json je = {{"source", PowerSourceName(e.source)}, {"rms_log_difference", e.rms_log_difference}};
    json values = json::array(), uncertainty = json::array();
    for (double p : e.power) values.push_back(std::isfinite(p) ? json(p) : json(nullptr));
    for (double u : e.uncertainty) uncertainty.push_back(std::isfinite(u) ? json(u) : json(nullptr));
    je["per_image"] = values;
    je["uncertainty"] = uncertainty;
    if (e.source == PowerSource::kObject) je["iterations"] = e.iterations;
    json notes = json::object();
    for (size_t i = 0; i < e.notes.size(); ++i)
      if (!e.notes[i].empty()) notes[std::to_string(i)] = e.notes[i];
    if (!notes.empty()) je["notes"] = notes;
    estimates.push_back(je);
  }
  power["estimates"] = estimates;
  power["unit"] = "relative to a geometric mean of 1 over the images";
  j["power"] = power;
  return j;
}

void Run(FitCommandOptions& o) {
  PtmFormat ptm_format;
  ApplyFormat(o, &ptm_format);
  const FitInput input = LoadFitInput(o.input, o.images_dir);
  cv::Size size;
  int depth = CV_8U;
  if (!input.images.empty()) {
    const auto reader = OpenRowReader(input.images[0]);
    size = cv::Size(reader->width(), reader->height());
    depth = CV_MAT_DEPTH(reader->type());
  }
  const FitLights lights = ResolveLights(input, o, size);
  // What the fit would take without the lamps' positions: the near lamps are checked against it.
  FitLights distant;
  distant.directions = input.lights_in_object;
  distant.power = input.powers;
  if (lights.Near() && !o.no_lamp_check) o.fit.distant_lights = &distant;
  // The encoding matters to a fit in linear light and to every division by a lamp's falloff or
  // a flash's power; a code-value fit of distant steady lamps is the same whatever it is.
  const bool matters = o.fit.fit_space == FitSpace::kLinear || !lights.UnitIrradiance() ||
                       o.fit.power.source != PowerSource::kNone;
  o.fit.encoding = ChooseEncoding(input, o.encoding, depth, matters);
  // Validity masks: each distinct one checked whole before the fit (its size, a valid pixel),
  // so that a bad one is named before any work.
  o.fit.valid_masks = input.valid_masks;
  std::vector<std::filesystem::path> checked;
  for (const std::filesystem::path& m : input.valid_masks)
    if (!m.empty() && std::find(checked.begin(), checked.end(), m) == checked.end())
      ReadValidMask(m, size), checked.push_back(m);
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
  CompactSink compact_sink(scratch_dir);
  ExrSink exr_sink(o.output);
  FitSink* sink = &exr_sink;
  if (ext == ".ptm") sink = &ptm_sink;
  if (ext == ".rti") sink = &rti_sink;
  if (ext == ".json") sink = &compact_sink;
  const bool convert = (ext == ".ptm" || ext == ".rti") && (o.fit.factoring == Factoring::kPlane ||
                                         o.fit.fit_space == FitSpace::kLinear);
  RgbConvertingSink converting(sink, input.lights_in_object);
  FitSummary summary;
  try {
    summary = FitToSink(input.images, lights, o.fit, convert ? &converting : sink);
  } catch (const NumericalError& e) {
    throw NumericalError(o.input + ": " + e.what());  // Name the capture whose lights fail.
  }
  for (const std::string& w : summary.warnings) std::fprintf(stderr, "fit: warning: %s\n", w.c_str());
  if (convert && !cli::QuietRequested()) {
    const double rms = converting.conversion()->ResidualRms();
    std::fprintf(
        stderr,
        "fit: %s model converted to a per-channel %s fit of display values for %s: it differs "
        "from the fitted model by %.2f levels RMS at the capture's lights (%.1f dB)\n",
        o.fit.fit_space == FitSpace::kLinear ? "linear-light" : "plane-factored",
        BasisName(summary.basis).c_str(), o.output.c_str(), rms * 255,
        rms > 0 ? -20 * std::log10(rms) : 99.0);
  }
  if (ext == ".ptm" && summary.width % 4 != 0)
    std::fprintf(stderr, "fit: warning: width %d is not a multiple of 4, which RTIViewer needs for .ptm files\n",
                 summary.width);
  EnsureDirectory(std::filesystem::path(o.output).parent_path());
  const auto write_start = std::chrono::steady_clock::now();
  CompactStats compact;
  if (ext == ".ptm") ptm_sink.Write(o.output);
  else if (ext == ".rti") rti_sink.Write(o.output);
  else if (ext == ".json") compact = compact_sink.Write(o.output, o.compact);
  else exr_sink.Finish();
  // (An .exr's scanlines are written during the fit; this is only the closing of the file.)
  const double write_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();
  std::unique_ptr<HoldoutResult> holdout;
  if (o.holdout > 0) {
    // A check, not the product: when the lights left cannot carry the basis, the model stands
    // and the report says why there is no held-out PSNR.
    try {
      FitLights fitted = lights;  // At the powers the whole capture gave.
      fitted.power = summary.power;
      // The kind the fit chose (a learned kind at its planes), refitted without the k lights.
      FitOptions again = o.fit;
      if (!summary.kind.empty()) again.planes = summary.learned_planes;
      holdout = std::make_unique<HoldoutResult>(
          LeaveOutCheck(input.images, fitted, again, summary.Kind(), o.holdout));
    } catch (const Error& e) {
      summary.warnings.push_back("leave-" + std::to_string(o.holdout) + "-out check skipped: " + e.what());
      std::fprintf(stderr, "fit: warning: %s\n", summary.warnings.back().c_str());
    }
  }
  if (!o.report.empty()) {
    nlohmann::json report = ReportJson(summary, o, holdout.get(), write_seconds);
    if (convert)
      report["conversion"] = {
          {"from", o.fit.fit_space == FitSpace::kLinear ? "linear light" : "plane factoring"},
          {"to", "per-channel display values"},
          {"rms_levels", converting.conversion()->ResidualRms() * 255},
          {"what", "the converted model against the fitted one at the capture's lights"}};
    if (ext == ".json") report["compact"] = CompactStatsJson(compact, o.compact);
    WriteFileAtomic(o.report, report.dump(2) + "\n");
  }
  if (!cli::QuietRequested()) {
    std::fprintf(stderr, "fit: %s: %d images %dx%d, basis %s, factoring %s, condition %.3g, residual rms %.2f levels, %s\n",
                 o.output.c_str(), summary.images, summary.width, summary.height, summary.Kind().c_str(),
                 FactoringName(summary.factoring).c_str(), summary.solve.condition, summary.residual_rms * 255,
                 cli::FormatSeconds(summary.seconds_total).c_str());
    if (!summary.kind_scores.empty()) {
      std::string line;
      char part[64];
      for (const KindScore& k : summary.kind_scores) {
        std::snprintf(part, sizeof(part), " %s %.2f dB%s", k.kind.c_str(), k.folded_psnr_db,
                      k.partitions > 1 ? "*" : "");
        line += part;
      }
      std::fprintf(
          stderr,
          "fit: kinds by folded held-out PSNR:%s (* the near ones' means over %d partitions of "
          "the lights; the best learned kind beats every polynomial in %d of %d folds)\n",
          line.c_str(), kPartitions, summary.learned_folds_won, summary.learned_folds);
    }
    if (!o.fit.valid_masks.empty())
      std::fprintf(stderr,
                   "fit: validity masks: %ld pixels seen by every image, %ld by fewer (%ld of them "
                   "at a lower "
                   "order), %ld empty\n",
                   summary.pixels_full, summary.pixels_masked - summary.pixels_empty,
                   summary.pixels_reduced, summary.pixels_empty);
    if (summary.lamp_check.ran)
      std::fprintf(stderr, "fit: near lamps checked: %s\n", summary.lamp_check.Describe().c_str());
    if (summary.tile_px > 0)
      std::fprintf(stderr, "fit: near lamps: per-pixel directions and falloff, %d tiles of %d px (direction error <= %.2f deg)\n",
                   summary.tiles, summary.tile_px, summary.tile_error_deg);
    if (summary.power_source != PowerSource::kNone) {
      double lo = summary.power[0], hi = summary.power[0];
      for (double p : summary.power) lo = std::min(lo, p), hi = std::max(hi, p);
      std::fprintf(stderr, "fit: flash power from the %s: %.3f to %.3f of the mean (--no-power-normalise: all 1)\n",
                   PowerSourceName(summary.power_source).c_str(), lo, hi);
    }
    if (!summary.power_note.empty()) std::fprintf(stderr, "fit: flash power: %s\n", summary.power_note.c_str());
    if (holdout) std::fprintf(stderr, "fit: leave-%d-out PSNR %.2f dB\n", o.holdout, holdout->psnr_db);
    if (ext == ".json")
      std::fprintf(stderr, "fit: %s\n", DescribeCompactStats(compact, o.compact, static_cast<double>(summary.width) * summary.height).c_str());
  }
}

}  // namespace

void AddFitCommand(CLI::App& app) {
  auto o = std::make_shared<FitCommandOptions>();
  CLI::App* cmd = app.add_subcommand("fit", "Fit a relightable model to a capture");
  cmd->add_option("input", o->input, "capture.json, or an .lp light-position file")->required();
  cmd->add_option("-o,--output", o->output,
                  "Model: .exr (native, any basis/factoring), .ptm, .rti (HSH) or .json (compact 8-bit, learned kinds)")
      ->required();
  cmd->add_option("--images", o->images_dir, "Folder where .lp image names are found by basename");
  cmd->add_option("--basis", o->fit.basis, "auto (cross-validated, every kind) | ptm | hsh4 | hsh9 | hsh16 | rbf | bilinear (learned, .exr or .json)")
      ->capture_default_str();
  cmd->add_option("--planes", o->fit.planes, "Learned kinds: PCA coefficients per pixel (K)")->capture_default_str();
  cmd->add_option("--factoring", o->factoring,
                  "rgb | malzbender | length | plane (default: malzbender for LRGB .ptm, else rgb)");
  cmd->add_option("--format", o->format, ".ptm layout: rgb (per channel, most accurate) | lrgb (half the size)")
      ->capture_default_str();
  cmd->add_option("--compact-jpeg", o->compact.jpeg_quality,
                  ".json: planes as grey JPEG images at this quality (1..100) instead of lossless PNG")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--compact-clip", o->compact.clip_fraction,
                  ".json: share of each plane's values clamped at each end of its 8-bit range "
                  "(default: per plane, the share up to 1e-3 of least estimated error)")
      ->check(CLI::Range(0.0, 0.05));
  cmd->add_flag("--no-learned", o->no_learned, "--basis auto chooses among the polynomial bases only (not rbf or bilinear)");
  cmd->add_flag("--no-refit", o->no_refit, "Fit each sample's own factored luminance (skip the report's refit)");
  cmd->add_flag("--no-chroma-average", o->no_chroma_average, "Chroma of the mean colour, not the mean of per-image chroma");
  cmd->add_option("--fit-space", o->fit_space,
                  "Least squares in: code (the photographs' own values, what is displayed; best on real "
                  "captures, docs/accuracy.md) | linear (light decoded with the encoding; renders re-encode)")
      ->capture_default_str();
  cmd->add_flag("--linear", o->linear, "The same as --fit-space linear");
  cmd->add_option("--encoding", o->encoding,
                  "How the photographs encode light, overriding the manifest and the files: srgb | linear | gamma G");
  cmd->add_flag("!--no-censor", o->fit.censor_clipped,
                "Fit clipped samples as measured values instead of as censored (at least full scale)");
  cmd->add_option("--max-condition", o->fit.solve.max_condition, "Regularise the light matrix above this condition number")->capture_default_str();
  cmd->add_flag("--fail-ill-conditioned", o->fail_ill_conditioned, "Exit 3 instead of regularising an ill-conditioned light matrix");
  cmd->add_option("--report", o->report, "Write a JSON report (conditioning, residuals, timings, selection)");
  cmd->add_option("--holdout", o->holdout, "Leave-k-out check: PSNR at k lights left out of a second fit (in the report)");
  cmd->add_option("--power", o->power,
                  "Flash power per image from: auto (the --reference region if given; else, for a near lamp or "
                  "a capture with spheres, the spheres when they tell at least half the images, else the "
                  "object; else none; applied only when it jitters from shot to shot beyond its "
                  "uncertainty) | object | reference | spheres | none")
      ->capture_default_str();
  cmd->add_flag("--no-power-normalise", o->no_power_normalise, "Fit every image at power 1 (the same as --power none)");
  cmd->add_option("--reference", o->reference,
                  "x,y,width,height: a flat grey or white card in the images (pixels) for the flash powers");
  cmd->add_option("--tile-tolerance", o->fit.tile_tolerance_deg,
                  "Near lamps: largest direction error (degrees) of the light matrix a tile of pixels shares")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 45.0));
  cmd->add_option("--surface-height", o->surface_height,
                  "Near lamps: the surface's height (pixels) above the plane the lamp positions are measured from")
      ->capture_default_str();
  cmd->add_option("--dome-diameter", o->dome_diameter,
                  "Lamps without a position sit on a dome of this diameter, in image widths (relight's -3)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag(
      "--no-lamp-check", o->no_lamp_check,
      "Keep near lamps (--dome-diameter, the manifest's positions) even when distant lights "
      "predict the "
      "photographs better (by default such lamps are refused, exit 3, with what was measured)");
  cmd->add_option("--threads", o->fit.threads, "Threads (0: all cores)")->capture_default_str();
  cmd->add_flag("!--decode-twice", o->fit.replay_decoded,
                "With --basis auto, decode the photographs again for the fit instead of replaying the sampling "
                "pass's decoded capture from a scratch file beside the output (less disk traffic)");
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
