// ptm publish MODEL -o DIR [--title T] [--credit C] [--license L]: a static web site (our
// WebGL2 viewer and a Deep Zoom pyramid of the model's 8-bit planes) that any static file
// server serves (publish/site.h, docs/rendering.md "Publishing on the web").
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/error.h"
#include "capture/base/memory.h"
#include "capture/codecs/image_io.h"
#include "model/model_rows.h"
#include "publish/site.h"

namespace ptm {
namespace {

struct PublishCommandOptions {
  std::string model;             // Model file (.exr, .ptm, .rti).
  std::string output;            // Site folder.
  publish::PublishOptions site;  // Title, credit, licence, tiles.
};

// For a .ptm or .rti, decoded whole: the half-size images and a band, with room to spare.
constexpr uint64_t kPublishBytesPerPixel = 64;
// Streamed from a .exr: a quarter of the full size's bytes (up to 16 planes' bytes a pixel, the
// normal's twice) held at half size, bands of 256 rows beside them.
constexpr uint64_t kStreamedBytesPerPixel = 16;

// A native .exr streams a band of rows at a time (nothing near its float model's size is
// held); a .ptm or .rti is decoded whole first, within the machine's memory.
std::unique_ptr<ModelRows> OpenRows(const std::string& path, Model* held) {
  if (LowerExtension(path) == ".exr") {
    std::unique_ptr<ModelRows> rows = OpenModelRows(path);
    const Model& shape = rows->Shape();
    CheckMemory(path,
                "publishing this " + std::to_string(shape.width) + "x" +
                    std::to_string(shape.height) + " model (its half-size images)",
                shape.Pixels() * kStreamedBytesPerPixel);
    return rows;
  }
  *held = cli::ReadModelWithinMemory(path, "publishing", kPublishBytesPerPixel);
  return ModelRowsOf(*held);
}

void Run(PublishCommandOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  Model held;
  const std::unique_ptr<ModelRows> rows = OpenRows(o.model, &held);
  const Model& model = rows->Shape();
  const double read_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.site.title.empty()) o.site.title = std::filesystem::path(o.model).stem().string();
  o.site.quiet = cli::QuietRequested();
  // Pixels no photograph saw (the fit's coverage channel) are published transparent.
  const publish::PublishSummary s = publish::PublishModel(*rows, o.model, o.output, o.site);
  if (cli::QuietRequested()) return;
  const publish::Fidelity& f = s.tiles.fidelity;
  std::fprintf(
      stderr,
      "publish: %s -> %s/ (%dx%d %s, %zu planes in %zu images, %d levels, %ld tiles, %.1f MB) in "
      "%s "
      "(open %s, ranges %s, tiles %s: of which reading rows %s, quantising %s)\n"
      "publish: 8-bit planes against the float model (default mode, %ld samples): PSNR %.2f dB, "
      "mean %.2f levels, 99th percentile %.1f, max %.1f\n"
      "publish: serve it, e.g. python3 -m http.server --bind 127.0.0.1 8000 --directory %s, "
      "and open http://127.0.0.1:8000/ (file:// does not work; README.txt)\n",
      o.model.c_str(), o.output.c_str(), model.width, model.height, BasisName(model.basis).c_str(),
      s.layout.planes.size(), s.layout.images.size(), s.levels, s.tiles.tiles, s.site_bytes / 1e6,
      cli::FormatSeconds(read_seconds + s.seconds).c_str(),
      cli::FormatSeconds(read_seconds).c_str(), cli::FormatSeconds(s.seconds_planes).c_str(),
      cli::FormatSeconds(s.seconds_tiles).c_str(), cli::FormatSeconds(s.tiles.seconds_read).c_str(),
      cli::FormatSeconds(s.tiles.seconds_quantise).c_str(), f.samples, f.psnr_db, f.mean_levels,
      f.p99_levels, f.max_levels, o.output.c_str());
}

}  // namespace

void AddPublishCommand(CLI::App& app) {
  auto o = std::make_shared<PublishCommandOptions>();
  CLI::App* cmd = app.add_subcommand("publish",
                                     "Write a static web site that relights the model in any "
                                     "browser with WebGL2 (serve the folder)");
  cmd->add_option("model", o->model, "Model file: .exr (native), .ptm or .rti")->required();
  cmd->add_option("-o,--output", o->output,
                  "Site folder (refused when it exists and is not empty, unless --force)")
      ->required();
  cmd->add_option("--title", o->site.title,
                  "Title shown in the page (default: the model file's name)");
  cmd->add_option("--credit", o->site.credit, "Credit line shown under the view");
  cmd->add_option("--license", o->site.license,
                  "Licence shown under the view (a URL becomes a link)");
  cmd->add_option("--tile-format", o->site.tile_format,
                  "jpg (small) or png (the 8-bit planes exactly)")
      ->capture_default_str();
  cmd->add_option("--quality", o->site.tiles.jpeg_quality,
                  "JPEG quality of jpg tiles at full size and half (1-100)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--overview-quality", o->site.tiles.overview_quality,
                  "JPEG quality of the smaller levels (the first, fitted view), at most --quality")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_flag("--force", o->site.force, "Replace an existing non-empty output folder");
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
