// ptm simulate SCENE.json -o DIR: renders a synthetic capture with ground truth
// (docs/simulator.md describes the scene keys, the effects and the output layout).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/sim/simulate.h"

namespace ptm {
namespace {

struct SimulateCommandOptions {
  std::string scene;   // Scene description (JSON).
  std::string output;  // Output folder; created when missing, files in it are replaced.
};

void Run(const SimulateCommandOptions& o) {
  SimulateOptions options;
  options.quiet = cli::QuietRequested();
  const SimulateSummary s = Simulate(o.scene, o.output, options);
  // The summary is the command's result, so it is printed even with --quiet.
  std::printf("simulate: %d images + %d held-out, %dx%d, passes %s, in %s\n", s.images, s.heldout,
              s.width, s.height, s.effects.c_str(), cli::FormatSeconds(s.seconds).c_str());
  const std::filesystem::path dir = s.capture_path.parent_path();
  std::printf("simulate: manifest %s, photographs in %s, ground truth in %s\n",
              s.capture_path.c_str(), (dir / "images").c_str(), (dir / "truth").c_str());
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Render a synthetic capture with ground truth from a JSON scene (docs/simulator.md).\n"
      "Writes DIR/images/img_NNN.*, DIR/capture.json and DIR/truth/ (lights_camera.lp, "
      "lights_object.lp, normals.exr/.png, albedo.png, mask.png, heldout.lp + heldout/, "
      "turntable.json for turntable scenes, scene.json).");
  cmd->add_option("scene", o->scene,
                  "Scene file (JSON, \"format\": \"ptmkit-scene\"); e.g. samples/demo.json")
      ->required();  // A missing file is bad input (exit 2), reported by Simulate.
  cmd->add_option("-o,--output", o->output,
                  "Output folder, created if missing; files already there with the same names are "
                  "replaced")
      ->required();
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
