// ptm register capture.json -o DIR: undo the turntable rotation (or camera motion), bring every
// image onto the reference, turn the lights into the object's frame.
#include <cstdio>
#include <filesystem>
#include <locale>
#include <sstream>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/error.h"
#include "capture/manifest.h"
#include "register/register.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

struct RegisterCommandOptions {
  std::string input;           // capture.json
  std::string output;          // Output folder.
  std::string reference = "0"; // Index or file name of the reference image.
  std::string motion = "euclidean";
  std::string representation = "gradient";
  std::string center;          // "x,y" pixels, or empty.
  std::string mask;            // Reference-frame mask image, or empty.
  std::string disc;            // "x,y,r" reference pixels, or empty.
  RegisterOptions reg;
};

Eigen::Vector2d ParseCenter(const std::string& text) {
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  double x, y;
  char comma;
  if (!(in >> x >> comma >> y) || comma != ',' || !(in >> std::ws).eof())
    throw UsageError("--center '" + text + "': give x,y in pixels (e.g. 199.5,149.5)");
  return {x, y};
}

reg::Disc ParseDisc(const std::string& text) {
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  double x, y, r;
  char a, b;
  if (!(in >> x >> a >> y >> b >> r) || a != ',' || b != ',' || !(in >> std::ws).eof())
    throw UsageError("--disc '" + text +
                     "': give x,y,r in reference pixels (e.g. 199.5,149.5,140)");
  return {{x, y}, r};
}

int ResolveReference(const std::string& text, const Capture& capture) {
  for (size_t i = 0; i < capture.images.size(); ++i)
    if (capture.images[i].path.filename().string() == text) return static_cast<int>(i);
  if (!text.empty() && text.find_first_not_of("0123456789") == std::string::npos)
    return std::stoi(text);
  throw UsageError("--reference '" + text + "': neither an image index nor a file name of the capture");
}

void PrintSummary(const RegisterCommandOptions& o, const RegisterSummary& s) {
  for (const std::string& w : s.warnings) std::fprintf(stderr, "register: warning: %s\n", w.c_str());
  if (cli::QuietRequested()) return;
  std::fprintf(stderr, "register: %s: %d images (%s): %d ok, %d fallback, %d suspect, %d failed\n",
               o.output.c_str(), s.images, s.methods.c_str(), s.ok, s.fallback, s.suspect, s.failed);
  if (s.center_px)
    std::fprintf(stderr, "register: turntable centre (%.3f, %.3f) px\n", s.center_px->x(),
                 s.center_px->y());
  if (!s.unchecked_note.empty()) std::fprintf(stderr, "register: note: %s\n", s.unchecked_note.c_str());
  if (!s.search_report.empty()) std::fprintf(stderr, "register: %s\n", s.search_report.c_str());
  if (!s.encoding_report.empty()) std::fprintf(stderr, "register: %s\n", s.encoding_report.c_str());
  std::fprintf(
      stderr,
      "register: validity masks (%s/masks): valid %.1f%% of the frame in the least image, %.1f%% "
      "on average, %.1f%% in every image\n",
      o.output.c_str(), 100 * s.valid_fraction_min, 100 * s.valid_fraction_mean,
      100 * s.valid_fraction_common);
  if (s.relit_iterations > 0)
    std::fprintf(stderr, "register: relit refinement: %d iterations, last update %.4f px\n",
                 s.relit_iterations, s.relit_last_update_px);
  std::fprintf(
      stderr,
      "register: read %s, search %s, features %s, ecc %s, turntable %s, relit %s, write %s, "
      "masks %s, overlays %s; total %s (%.3f s per image)\n",
      cli::FormatSeconds(s.seconds_read).c_str(), cli::FormatSeconds(s.seconds_search).c_str(),
      cli::FormatSeconds(s.seconds_features).c_str(), cli::FormatSeconds(s.seconds_ecc).c_str(),
      cli::FormatSeconds(s.seconds_turntable).c_str(), cli::FormatSeconds(s.seconds_relit).c_str(),
      cli::FormatSeconds(s.seconds_write).c_str(), cli::FormatSeconds(s.seconds_masks).c_str(),
      cli::FormatSeconds(s.seconds_overlays).c_str(), cli::FormatSeconds(s.seconds_total).c_str(),
      s.seconds_total / std::max(1, s.images));
}

void Run(RegisterCommandOptions& o) {
  RegisterOptions& r = o.reg;
  if (!reg::ParseMotion(o.motion, &r.motion))
    throw UsageError("--motion '" + o.motion + "': translation, euclidean, affine or homography");
  if (!reg::ParseRepresentation(o.representation, &r.representation))
    throw UsageError("--representation '" + o.representation + "': gradient or intensity");
  if (!o.center.empty()) r.center_px = ParseCenter(o.center);
  if (r.turntable.fix_center && !r.center_px) throw UsageError("--fix-center needs --center");
  r.mask = o.mask;
  if (!o.disc.empty()) r.disc = ParseDisc(o.disc);
  r.quiet = cli::QuietRequested();
  r.reference = ResolveReference(o.reference, ReadCapture(o.input));
  r.Check();
  RegisterResult result;
  const RegisterSummary s = RunRegister(o.input, o.output, r, &result);
  PrintSummary(o, s);
  // The files are there to look at; the exit code says whether they are to be trusted.
  const ImageRegistration& reference = result.images[static_cast<size_t>(s.reference)];
  if (reference.status != RegisterStatus::kOk)
    throw NumericalError(o.input + ": the reference " + reference.path.filename().string() + " is " +
                         ToString(reference.status) + ": " + reference.reason + "; see " +
                         (fs::path(o.output) / "overlays").string() + " (or choose another with --reference)");
  if (s.ok < r.min_ok_fraction * s.images) {
    char line[160];
    std::snprintf(line, sizeof(line),
                  ": only %d of %d images registered ok (%d fallback, %d suspect, %d failed; "
                  "--min-ok-fraction %.2f); see ",
                  s.ok, s.images, s.fallback, s.suspect, s.failed, r.min_ok_fraction);
    throw NumericalError(o.input + line + (fs::path(o.output) / "overlays").string() +
                         " and the warnings above");
  }
}

void AddEccOptions(CLI::App* cmd, RegisterCommandOptions* o) {
  RegisterOptions& r = o->reg;
  cmd->add_option("--motion", o->motion,
                  "ECC transform without the turntable model: translation | euclidean | affine | "
                  "homography")->capture_default_str();
  cmd->add_option("--representation", o->representation,
                  "What pairwise ECC compares: gradient (of the log image) | intensity")
      ->capture_default_str();
  cmd->add_option("--levels", r.ecc.pyramid_levels, "ECC pyramid levels (coarse to fine)")
      ->capture_default_str();
  cmd->add_option("--ecc-iterations", r.ecc.iterations, "Most ECC iterations per level")
      ->capture_default_str();
  cmd->add_option("--ecc-epsilon", r.ecc.epsilon, "ECC stops when the correlation gains less")
      ->capture_default_str();
  cmd->add_option("--ecc-smoothing", r.ecc.smoothing, "ECC's Gaussian filter size (odd)")
      ->capture_default_str();
  cmd->add_option("--max-ecc-jump", r.max_ecc_jump_px,
                  "ECC moving the corners further than this (px) from its start has not converged")
      ->capture_default_str();
}

void AddFeatureOptions(CLI::App* cmd, RegisterCommandOptions* o) {
  reg::FeatureOptions& f = o->reg.features;
  cmd->add_option("--detector", f.detector, "Keypoints: sift | orb | akaze")->capture_default_str();
  cmd->add_option("--max-features", f.max_features, "Most keypoints per image")->capture_default_str();
  cmd->add_option("--ratio", f.ratio, "Lowe's ratio test")->capture_default_str();
  cmd->add_option("--feature-motion", f.motion, "RANSAC model: similarity | affine")
      ->capture_default_str();
  cmd->add_option("--ransac-px", f.ransac_px, "RANSAC inlier threshold, working pixels")
      ->capture_default_str();
  cmd->add_option("--min-inliers", f.min_inliers, "Fewer inliers: the feature match failed")
      ->capture_default_str();
  cmd->add_option("--outlier-residuals", o->reg.outlier_residuals,
                  "Self-check: a final relit residual this many robust sigmas above the "
                  "capture's median makes the image suspect")
      ->capture_default_str();
  cmd->add_option("--max-model-residual", o->reg.max_model_residual_px,
                  "Self-check: an image whose own alignment is this far (px) from the turntable "
                  "model's is suspect")
      ->capture_default_str();
  cmd->add_flag("--keep-flagged", o->reg.keep_flagged, "Also write suspect images to capture.json");
  cmd->add_option("--min-ok-fraction", o->reg.min_ok_fraction,
                  "Fewer images ok than this share: exit 3 (the files are still written)")
      ->capture_default_str();
  cmd->add_option("--max-nominal-gap", o->reg.max_nominal_gap_deg,
                  "A feature match this many degrees from the manifest's turntable_deg is wrong")
      ->capture_default_str();
}

void AddModelOptions(CLI::App* cmd, RegisterCommandOptions* o) {
  RegisterOptions& r = o->reg;
  cmd->add_option("--center", o->center,
                  "Turntable centre x,y in pixels: the start (default the image centre)");
  cmd->add_flag("--fix-center", r.turntable.fix_center, "Keep --center instead of estimating it");
  cmd->add_option("--loss", r.turntable.loss, "Turntable model's robust loss: cauchy | huber | none")
      ->capture_default_str();
  cmd->add_option("--loss-scale", r.turntable.loss_scale, "Where the loss bends, in sigmas")
      ->capture_default_str();
  cmd->add_option("--turntable-iterations", r.turntable.max_iterations, "Ceres iterations")
      ->capture_default_str();
  cmd->add_option("--relit-iterations", r.relit_iterations, "Most relit iterations on the coarsest level (half that on each finer one)")
      ->capture_default_str();
  cmd->add_option("--relit-fine-iterations", r.relit_fine_iterations,
                  "... on the finest level when there are coarser ones")->capture_default_str();
  cmd->add_option("--relit-tolerance", r.relit_tolerance_px,
                  "Relit refinement stops when no image moves more (px)")->capture_default_str();
  cmd->add_option("--relit-basis", r.relit_basis,
                  "Provisional model: robust (per pixel, shadows dropped) | linear | quadratic (PTM)")->capture_default_str();
  cmd->add_option("--relit-levels", r.relit_levels,
                  "Most pyramid levels of the relit refinement (coarse to fine; none under 48 px)")->capture_default_str();
  cmd->add_option("--relit-align", r.relit_align,
                  "Relit alignment: gn (Gauss-Newton) | ecc (cv::findTransformECC)")
      ->capture_default_str();
  cmd->add_option("--relit-steps", r.relit_steps, "Gauss-Newton steps per image per iteration")
      ->capture_default_str();
  cmd->add_option("--outlier-sigmas", r.outlier_sigmas,
                  "Relit residuals beyond this many robust sigmas (shadows) are masked")
      ->capture_default_str();
}

}  // namespace

void AddRegisterCommand(CLI::App& app) {
  auto o = std::make_shared<RegisterCommandOptions>();
  RegisterOptions& r = o->reg;
  CLI::App* cmd = app.add_subcommand(
      "register", "Bring every image onto the reference (turntable rotation undone), lights into "
                  "the object frame");
  cmd->add_option("input", o->input, "capture.json")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output,
                  "Folder for images/, masks/ (validity masks), capture.json, registration.json "
                  "and overlays/")
      ->required();
  cmd->add_option("--reference", o->reference, "Reference image: index or file name")
      ->capture_default_str();
  cmd->add_option("--method", r.methods,
                  "auto, or a comma list of nominal, features, ecc, turntable, relit (auto: "
                  "turntable captures features,turntable,relit; manual ones features,ecc)")
      ->capture_default_str();
  AddEccOptions(cmd, o.get());
  AddFeatureOptions(cmd, o.get());
  AddModelOptions(cmd, o.get());
  cmd->add_option("--encoding,--input", r.encoding,
                  "How the photographs' 8/16-bit values encode light: auto | srgb | linear | "
                  "'gamma G' (decoded to "
                  "linear light first). auto: the files' tags, else the manifest's, else the "
                  "Lambertian test after "
                  "alignment; recorded in the registered capture.json. --input: the older name")
      ->capture_default_str();
  cmd->add_option("--work-size", r.work_size,
                  "Estimate at most this long a side, pixels (0: full size)")->capture_default_str();
  cmd->add_option("--feature-size", r.feature_size,
                  "Keypoints on images at most this long a side, pixels (0: the working size)")
      ->capture_default_str();
  cmd->add_option("--min-contrast", r.min_contrast,
                  "Images with less texture fail (gradient contrast)")->capture_default_str();
  cmd->add_option("--mask", o->mask, "Mask in the reference frame: non-zero where the object is");
  cmd->add_option(
      "--disc", o->disc,
      "x,y,r: the part of the scene that turns (the turntable's top), a disc in reference pixels; "
      "outside "
      "it nothing is the object (estimation and validity masks; no static background is searched)");
  cmd->add_option("--interpolation", r.interpolation,
                  "Resampling of the written images: cubic | linear | lanczos (a pixel whose "
                  "kernel reaches beyond "
                  "the photograph is invalid in its mask, DIR/masks/)")
      ->capture_default_str();
  cmd->add_flag("--overlays,!--no-overlays", r.overlays,
                "Write overlays/ (checkerboards, difference maps, matches, contact sheet); default on");
  cmd->add_option("--keep-decoded", r.keep_decoded_mb,
                  "Keep the decoded photographs for writing up to this many MiB (else decode twice)")
      ->capture_default_str();
  cmd->add_option("--threads", r.threads, "Threads (0: all cores)")->capture_default_str();
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
