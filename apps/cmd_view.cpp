// ptm view MODEL [--light X,Y,Z] [--mode ...] [--screenshot OUT.png]: the interactive GLFW
// viewer, or one frame of it written at the model's size.
#include <cstdio>
#include <filesystem>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/model_io.h"
#include "render/gl_context.h"
#include "render/viewer.h"

namespace ptm {
namespace {

struct ViewCommandOptions {
  std::string model;             // Model file (.exr, .ptm, .rti).
  std::string light = "0,0,1";   // Initial light.
  std::string mode = "default";  // Initial mode: default | normals | diffuse-gain | specular.
  std::string screenshot;        // When set: write one frame here and exit (no interaction).
  bool no_overlay = false;       // Hide the light-direction widget.
  ViewerOptions viewer;          // Window limits and the render options.
};

void Run(ViewCommandOptions& o) {
  if (!ParseRenderMode(o.mode, &o.viewer.render.mode))
    throw UsageError("--mode must be default, normals, diffuse-gain or specular, not '" + o.mode +
                     "'");
  if (o.viewer.max_window_width < 64 || o.viewer.max_window_height < 64)
    throw UsageError("--max-width and --max-height must be at least 64");
  o.viewer.render.light_in_object = cli::ParseLight(o.light);
  // A screenshot's render (3 floats a pixel) and image; the window's frame is no larger.
  constexpr uint64_t kViewBytesPerPixel = 3 * sizeof(float) + 3 * 2;
  const Model model = cli::ReadModelWithinMemory(o.model, "viewing", kViewBytesPerPixel);
  if (!o.screenshot.empty()) {
    const std::filesystem::path out = o.screenshot;
    EnsureDirectory(out.parent_path());
    WriteImageAtomic(out, RenderToImage(ViewerScreenshot(model, o.viewer.render), model));
    if (!cli::QuietRequested())
      std::fprintf(stderr, "view: screenshot %s (%dx%d, %s)\n", out.c_str(), model.width,
                   model.height, o.mode.c_str());
    return;
  }
  o.viewer.title = std::filesystem::path(o.model).filename().string();
  o.viewer.overlay = !o.no_overlay;
  o.viewer.verbose = !cli::QuietRequested();
  try {
    RunViewer(model, o.viewer);
  } catch (const GlError& e) {
    throw GlError(o.model + ": " + std::string(e.what()).substr(4), e.code());  // Names the file.
  }
}

}  // namespace

void AddViewCommand(CLI::App& app) {
  auto o = std::make_shared<ViewCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("view", "Relight a model interactively in a window (GLFW, OpenGL 3.3)");
  cmd->add_option("model", o->model, "Model file: .exr (native), .ptm or .rti")->required();
  cmd->add_option("-l,--light", o->light, "Initial light: x,y,z, lu,lv or az=DEG,el=DEG")
      ->capture_default_str();
  cmd->add_option("--mode", o->mode, "Initial mode: default | normals | diffuse-gain | specular")
      ->capture_default_str();
  cmd->add_option("--gain", o->viewer.render.diffuse_gain, "Diffuse gain g (diffuse-gain mode)")
      ->capture_default_str();
  cmd->add_option("--kd", o->viewer.render.specular_kd, "Diffuse weight (specular mode)")
      ->capture_default_str();
  cmd->add_option("--ks", o->viewer.render.specular_ks, "Specular weight (specular mode)")
      ->capture_default_str();
  cmd->add_option("--exponent", o->viewer.render.specular_exponent,
                  "Phong exponent (specular mode)")
      ->capture_default_str();
  cmd->add_option(
      "--screenshot", o->screenshot,
      "Write one frame at the model's size to this image (same conversion as render) and exit");
  cmd->add_option("--max-width", o->viewer.max_window_width,
                  "Largest initial window width; bigger models are zoomed out")
      ->capture_default_str();
  cmd->add_option("--max-height", o->viewer.max_window_height, "Largest initial window height")
      ->capture_default_str();
  cmd->add_flag("--no-overlay", o->no_overlay, "Hide the light-direction widget");
  cli::AddQuietFlag(cmd);
  cmd->footer("Controls:\n" + ViewerControls() +
              "Needs an X display (DISPLAY); `ptm render --gpu` renders without one.");
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
