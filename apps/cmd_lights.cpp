// ptm lights capture.json -o DIR: light directions from glossy reference spheres.
#include <cstdio>
#include <sstream>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/error.h"
#include "lights/lights.h"

namespace ptm {
namespace {

struct LightsCommandOptions {
  std::string input;                 // capture.json
  std::string output;                // Output folder.
  std::vector<std::string> regions;  // "x,y,w,h" each.
  std::vector<std::string> spheres;  // "x,y,r" each.
  std::string hint_tolerance;        // "PX", "PERCENT%" or both, comma-separated.
  bool no_refine = false;            // Closed form only.
  LightsOptions lights;
};

Eigen::Vector3d ParseSphere(const std::string& text) {
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  double v[3];
  char comma;
  if (!(in >> v[0] >> comma >> v[1] >> comma >> v[2]) || !(in >> std::ws).eof() || !(v[2] > 0))
    throw UsageError("--sphere '" + text +
                     "': give x,y,radius in pixels (centre column, row; e.g. 350,50,30)");
  return {v[0], v[1], v[2]};
}

// "3" (pixels), "5%" (of the radius) or "3,5%" (whichever is larger).
void ParseHintTolerance(const std::string& text, LightsOptions* o) {
  if (text.empty()) return;
  o->hint_tolerance_px = 0;
  o->hint_tolerance_fraction = 0;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    const bool percent = !part.empty() && part.back() == '%';
    if (percent) part.pop_back();
    size_t used = 0;
    double v = -1;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || !(v > 0))
      throw UsageError("--hint-tolerance '" + text +
                       "': give pixels, a percentage of the radius, or both (e.g. 5,5%)");
    (percent ? o->hint_tolerance_fraction : o->hint_tolerance_px) = percent ? v / 100 : v;
  }
}

void PrintSummary(const LightsCommandOptions& o, const LightsResult& r) {
  const LightsSummary& s = r.summary;
  for (const std::string& w : s.warnings) std::fprintf(stderr, "lights: warning: %s\n", w.c_str());
  if (cli::QuietRequested()) return;
  for (size_t k = 0; k < r.spheres.size(); ++k) {
    const SphereFit& f = r.spheres[k];
    std::fprintf(stderr,
                 "lights: sphere %zu (%s): centre (%.2f, %.2f) radius %.2f px, +-(%.3f, %.3f, "
                 "%.3f); outline %d points of %d rays, rms %.3f px (%s)\n",
                 k, f.from_hint ? "hint" : "detected", f.geom.x(), f.geom.y(), f.geom.z(),
                 f.geom_sigma.x(), f.geom_sigma.y(), f.geom_sigma.z(), f.edge_points, f.edge_rays,
                 f.edge_rms_px, f.composite.c_str());
  }
  std::fprintf(
      stderr,
      "lights: %s: %d images: %d ok, %d suspect, %d shadowed, %d no-highlight, %d ambiguous; %d "
      "written\n",
      o.output.c_str(), s.images, s.ok, s.suspect, s.shadowed, s.no_highlight, s.ambiguous,
      s.written);
  if (s.clip_depth_levels > 0) std::fprintf(stderr, "lights: clip level %s\n", s.clip_note.c_str());
  if (s.by_hand > 0 || s.dropped > 0)
    std::fprintf(stderr, "lights: %d light(s) or highlight(s) given by hand, %d image(s) dropped\n",
                 s.by_hand, s.dropped);
  if (s.refined)
    std::fprintf(stderr,
                 "lights: refined: uncertainty mean %.3f, max %.3f deg; moved the closed form by "
                 "mean %.3f, max %.3f deg\n",
                 s.mean_uncertainty_deg, s.max_uncertainty_deg, s.mean_refine_change_deg,
                 s.max_refine_change_deg);
  if (s.positions > 0)
    std::fprintf(stderr, "lights: %d near-light positions triangulated\n", s.positions);
  std::fprintf(stderr,
               "lights: %.1f ms per image finding highlights (+ %.1f ms decoding), refinement %s + "
               "covariance %s, total %s\n",
               s.seconds_per_image_ms, 1000 * s.seconds_decode / std::max(1, s.images),
               cli::FormatSeconds(s.seconds_refine).c_str(),
               cli::FormatSeconds(s.seconds_covariance).c_str(),
               cli::FormatSeconds(s.seconds_total).c_str());
}

void Run(LightsCommandOptions& o) {
  for (const std::string& r : o.regions)
    o.lights.regions.push_back(cli::ParseRegion(r, "--region"));
  for (const std::string& r : o.spheres) o.lights.spheres.push_back(ParseSphere(r));
  ParseHintTolerance(o.hint_tolerance, &o.lights);
  o.lights.refine = !o.no_refine;
  o.lights.quiet = cli::QuietRequested();
  o.lights.Check();
  LightsResult result;
  try {
    RunLights(o.input, o.output, o.lights, &result);
  } catch (const NumericalError&) {
    if (!result.images.empty()) PrintSummary(o, result);  // Too few ok: say what was found.
    throw;
  }
  PrintSummary(o, result);
}

// Where the spheres are and what counts as a highlight.
void AddFindOptions(CLI::App* cmd, LightsCommandOptions* o) {
  LightsOptions& l = o->lights;
  cmd->add_option("--sphere", o->spheres,
                  "A sphere at x,y,radius (pixels; repeatable), used instead of the manifest's "
                  "hints");
  cmd->add_option("--hint-tolerance", o->hint_tolerance,
                  "How rough the hints are: pixels, a percentage of the radius, or both (e.g. "
                  "5,5%); a hinted sphere moves no further, and a hint its rim cannot confirm "
                  "stands with this in its lights' uncertainty (default: 2,2%)");
  cmd->add_option("--rim-blur", l.rim_blur_px,
                  "The lens' spread at the sphere's rim (Gaussian sigma, pixels); 0: measured "
                  "from the images")
      ->capture_default_str();
  cmd->add_flag("--detect", l.detect, "Find the spheres even when the manifest has hints");
  cmd->add_option(
      "--region", o->regions,
      "Find spheres (ignoring hints) with centres in x,y,width,height (pixels; repeatable)");
  cmd->add_option("--max-spheres", l.max_spheres, "Most spheres detection keeps")
      ->capture_default_str();
  cmd->add_option("--min-radius", l.min_radius_px,
                  "Smallest sphere radius detection looks for, pixels")
      ->capture_default_str();
  cmd->add_option("--max-radius", l.max_radius_px,
                  "Largest sphere radius, pixels (0: half the shorter side)")
      ->capture_default_str();
  cmd->add_option("--detect-images", l.detect_images,
                  "Images (evenly spaced) decoded to find the spheres")
      ->capture_default_str();
  cmd->add_option("--min-highlight-fraction", l.min_highlight_fraction,
                  "A sphere shows a highlight in at least this share of images")
      ->capture_default_str();
  cmd->add_option("--min-contrast", l.min_highlight_contrast,
                  "Least highlight peak above the median image (full scale 1)")
      ->capture_default_str();
  cmd->add_option("--max-highlight-area", l.max_highlight_area,
                  "Blobs covering more of the disc (at half peak) are not highlights")
      ->capture_default_str();
  cmd->add_option("--ambiguous-ratio", l.ambiguous_ratio,
                  "A second blob with this share of the first's energy: ambiguous")
      ->capture_default_str();
  cmd->add_option("--shadowed-ratio", l.shadowed_ratio,
                  "A peak below this share of the typical peak: shadowed")
      ->capture_default_str();
}

void AddRefineOptions(CLI::App* cmd, LightsCommandOptions* o) {
  LightsOptions& l = o->lights;
  cmd->add_flag("--no-refine", o->no_refine, "Closed form only: no Ceres refinement or covariance");
  cmd->add_option("--loss", l.loss, "Robust loss of the refinement: huber | cauchy | none")
      ->capture_default_str();
  cmd->add_option("--loss-scale", l.loss_scale,
                  "Where the robust loss bends, in standard deviations")
      ->capture_default_str();
  cmd->add_option("--supersample", l.supersample,
                  "Sub-samples per pixel side in the highlight model")
      ->capture_default_str();
  cmd->add_option("--max-iterations", l.max_iterations, "Ceres iterations per solve")
      ->capture_default_str();
}

}  // namespace

void AddLightsCommand(CLI::App& app) {
  auto o = std::make_shared<LightsCommandOptions>();
  LightsOptions& l = o->lights;
  CLI::App* cmd = app.add_subcommand(
      "lights", "Light directions from glossy reference spheres in the photographs");
  cmd->add_option("input", o->input, "capture.json (sphere hints in it are used unless --detect)")
      ->required();
  cmd->add_option("-o,--output", o->output,
                  "Folder for lights.json, lights.lp, capture.json and overlays/")
      ->required();
  AddFindOptions(cmd, o.get());
  AddRefineOptions(cmd, o.get());
  cmd->add_flag("--keep-flagged", l.keep_flagged,
                "Also write shadowed, ambiguous and suspect images to capture.json and lights.lp");
  cmd->add_option("--drop", l.drop,
                  "Leave out the image of this file name (repeatable), e.g. one whose light is "
                  "wrong");
  cmd->add_flag("--allow-behind", l.allow_behind,
                "Lamps behind the object's plane (light z <= 0) are not suspect: back lighting");
  cmd->add_option("--min-ok-fraction", l.min_ok_fraction,
                  "Fewer images than this share passing every check: exit 3")
      ->capture_default_str();
  cmd->add_option("--min-parallax", l.min_parallax_deg,
                  "Triangulate near lights only when sphere rays differ by this many degrees")
      ->capture_default_str();
  cmd->add_flag("--overlays,!--no-overlays", l.overlays,
                "Write overlays/ (per-image crops, polar plot, contact sheet); default on");
  cmd->add_option("--threads", l.threads, "Threads (0: all cores)")->capture_default_str();
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
