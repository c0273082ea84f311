// The GL 3.3 renderer: the same images as the CPU renderer (cpu_render.h, derived.h), every
// basis, factoring and mode, from coefficients uploaded once into float textures; a frame
// changes only uniforms. Layout, formulas and caveats: docs/rendering.md.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "model/model.h"
#include "render/cpu_render.h"
#include "render/gl_context.h"

namespace ptm {

// Where the model's pixel rectangle lands in the bound framebuffer's viewport:
// clip = pixel * scale + offset, with pixel = (col, row) in model pixels, row 0 the top row.
struct GlPlacement {
  float scale_x = 1.0f;   // Clip units per model pixel, horizontally.
  float scale_y = 1.0f;   // Clip units per model pixel, vertically (negative: row 0 on top).
  float offset_x = 0.0f;  // Clip x of the model's corner (col 0, row 0).
  float offset_y = 0.0f;  // Clip y of that corner.
};

// Placement that fills a width x height framebuffer with model row r on framebuffer row r,
// so glReadPixels (bottom row first) returns the model's top row first, as RenderModel does.
GlPlacement OffscreenPlacement(int width, int height);

struct GlRendererOptions {
  // Largest single texture: a model's layers are split over several 2D array textures so
  // none exceeds this (llvmpipe refuses textures over 1 GiB; drivers have similar limits).
  size_t max_texture_bytes = size_t{512} << 20;
};

class GlRenderer {
 public:
  // Compiles the shader for the model's basis and factoring and uploads its coefficients and
  // chroma once (RGBA32F 2D array textures, docs/rendering.md). Needs a current GL 3.3 core context
  // (EglContext or a GLFW window's), and that context current for every later call. `model` must
  // outlive the renderer: derived-mode data (luminance PTM, normal) are computed from it on the CPU
  // with derived.h's functions and uploaded on the first render in a non-default mode.
  // Throws GlError (model larger than the GL texture limits, out of memory, shader errors).
  explicit GlRenderer(const Model& model, const GlRendererOptions& options = {});
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  // Draws the model into the bound framebuffer and viewport at `placement`. Blending, depth
  // and scissor state are the caller's; this sets only its program, textures and uniforms.
  // `srgb_encode`: clamp and sRGB-encode as RenderToImage does for linear-light models (an
  // 8-bit window showing such a model); offscreen renders stay linear and unclamped.
  void Draw(const RenderOptions& options, const GlPlacement& placement, bool srgb_encode = false);
  // Draws at the model's size into the renderer's own RGBA32F framebuffer (no readback).
  void RenderOffscreen(const RenderOptions& options);
  // The last offscreen render in RenderModel's layout: CV_32FC3 (RGB) or CV_32FC1 (grey
  // models in the default mode), top row first, not clamped. `out` is reused when it fits.
  void ReadBack(cv::Mat* out);
  // RenderOffscreen then ReadBack: the GL twin of RenderModel(model, options, out).
  void Render(const RenderOptions& options, cv::Mat* out);
  // glFinish: waits until every queued frame is drawn (benchmarks time whole frames).
  void Finish();

  int Layers() const;            // RGBA32F layers holding the coefficients and chroma.
  int Textures() const;          // The textures those layers are split over.
  std::string Describe() const;  // GL_RENDERER, GL_VERSION and the texture layout.

 private:
  void Setup(const Model& model, const GlRendererOptions& options);  // The constructor's work.
  struct State;
  std::unique_ptr<State> state_;
};

// Renders on the GPU with no window and no X server: a surfaceless EGL context and a
// GlRenderer for one model, reused for any number of lights.
class GlOffscreenRenderer {
 public:
  explicit GlOffscreenRenderer(const Model& model);  // Throws GlError when GL is unusable.
  ~GlOffscreenRenderer();
  void Render(const RenderOptions& options, cv::Mat* out);
  GlRenderer& renderer() { return *renderer_; }
  std::string Describe() const;  // EGL and GL versions, renderer.

 private:
  std::unique_ptr<EglContext> context_;
  std::unique_ptr<GlRenderer> renderer_;
};

}  // namespace ptm
