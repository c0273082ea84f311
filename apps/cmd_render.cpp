// ptm render MODEL --light X,Y,Z -o OUT.png [--mode ...] [--gpu]: the CPU reference renderer,
// or the GL renderer through headless EGL.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/model_io.h"
#include "render/cpu_render.h"
#include "render/gl_context.h"
#include "render/gl_renderer.h"

namespace ptm {
namespace {

struct RenderCommandOptions {
  std::string model;                 // Model file (.exr, .ptm, .rti).
  std::vector<std::string> lights;   // One or more lights; several give OUT_<i>.png.
  std::string output;                // Output PNG (or TIFF) path.
  std::string mode = "default";      // default | normals | diffuse-gain | specular.
  RenderOptions render;              // Gains and exponents.
  bool gpu = false;                  // Render with GL (surfaceless EGL, no X server).
};

std::filesystem::path NumberedOutput(const std::filesystem::path& out, size_t i, size_t n) {
  if (n == 1) return out;
  return out.parent_path() / (out.stem().string() + "_" + std::to_string(i) + out.extension().string());
}

void Run(RenderCommandOptions& o) {
  if (!ParseRenderMode(o.mode, &o.render.mode))
    throw UsageError("--mode must be default, normals, diffuse-gain or specular, not '" + o.mode + "'");
  std::vector<Eigen::Vector3d> lights;
  for (const std::string& text : o.lights) lights.push_back(cli::ParseLight(text));
  // The render (3 floats a pixel) and the image written from it (3 values of up to 2 bytes).
  constexpr uint64_t kRenderBytesPerPixel = 3 * sizeof(float) + 3 * 2;
  const Model model = cli::ReadModelWithinMemory(o.model, "rendering", kRenderBytesPerPixel);
  const std::filesystem::path out = o.output;
  EnsureDirectory(out.parent_path());
  std::unique_ptr<GlOffscreenRenderer> gpu;  // The model is uploaded once for all lights.
  if (o.gpu) {
    try {
      gpu = std::make_unique<GlOffscreenRenderer>(model);
    } catch (const GlError& e) {
      throw GlError(o.model + ": " + (std::string(e.what()).substr(4)), e.code());  // Names the file.
    }
  }
  for (size_t i = 0; i < lights.size(); ++i) {
    o.render.light_in_object = lights[i];
    // A learned model does not extrapolate: a light beyond its limit outside the capture's
    // lights renders as the light at the limit (model/learned.h), which the user is told.
    const double outside = model.learned ? HullDistance(model.learned->hull, lights[i]) : 0;
    if (model.learned && outside > model.learned->hull_limit_rad)
      std::fprintf(stderr,
                   "render: warning: light %.3f,%.3f,%.3f lies %.2f rad outside the capture's lights; "
                   "the %s model renders it as the light %.2f rad outside them (it does not extrapolate)\n",
                   lights[i].x(), lights[i].y(), lights[i].z(), outside, model.learned->kind.c_str(),
                   model.learned->hull_limit_rad);
    auto start = std::chrono::steady_clock::now();
    cv::Mat render;
    if (gpu) gpu->Render(o.render, &render);
    else RenderModel(model, o.render, &render);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::filesystem::path path = NumberedOutput(out, i, lights.size());
    WriteImageAtomic(path, RenderToImage(render, model));
    if (!cli::QuietRequested())
      std::fprintf(stderr, "render: %s (%dx%d, light %.3f,%.3f,%.3f, %s%s) in %s\n", path.c_str(),
                   model.width, model.height, lights[i].x(), lights[i].y(), lights[i].z(),
                   o.mode.c_str(), gpu ? ", gpu" : "", cli::FormatSeconds(seconds).c_str());
  }
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Relight a model on the CPU (or the GPU, --gpu) and write an image");
  cmd->add_option("model", o->model, "Model file: .exr (native), .ptm or .rti")->required();
  cmd->add_option("-l,--light", o->lights,
                  "Light: x,y,z (e.g. -0.3,0.5,0.8), lu,lv, or az=DEG,el=DEG; repeat for several "
                  "images (OUT_0.png, OUT_1.png, ...)")
      ->required()->take_all();
  cmd->add_option("-o,--output", o->output, "Output image (.png; 16-bit for 16-bit and float models)")->required();
  cmd->add_option("--mode", o->mode, "default | normals | diffuse-gain | specular")->capture_default_str();
  cmd->add_option("--gain", o->render.diffuse_gain, "Diffuse gain g (diffuse-gain mode)")->capture_default_str();
  cmd->add_option("--kd", o->render.specular_kd, "Diffuse weight (specular mode)")->capture_default_str();
  cmd->add_option("--ks", o->render.specular_ks, "Specular weight (specular mode)")->capture_default_str();
  cmd->add_option("--exponent", o->render.specular_exponent, "Phong exponent (specular mode)")->capture_default_str();
  cmd->add_option("--threads", o->render.threads, "Threads (0: all cores; CPU only)")->capture_default_str();
  cmd->add_flag("--gpu", o->gpu, "Render with OpenGL 3.3 through headless EGL (no X server needed)");
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
