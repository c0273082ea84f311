#include "render/gl_renderer.h"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "render/gl_util.h"

namespace ptm {

GlPlacement OffscreenPlacement(int width, int height) {
  return {2.0f / width, 2.0f / height, -1.0f, -1.0f};
}

namespace {

// One linked program per mode, its uniform locations looked up once.
struct Program {
  GLuint id = 0;
  GLint size = -1, place = -1, texels = -1, w = -1, wp = -1, half = -1;
  GLint gain = -1, kd = -1, ks = -1, exponent = -1;
};

constexpr int kPrograms = 8;  // Four modes, each linear or sRGB-encoded.
int ProgramIndex(RenderMode mode, bool srgb) { return 2 * static_cast<int>(mode) + (srgb ? 1 : 0); }

}  // namespace

struct GlRenderer::State {
  const Model* model = nullptr;
  Program programs[kPrograms];  // Compiled on first use (the linear default at construction).
  GLuint vao = 0;
  int per_texture = 1;     // Layers per texture, both stacks.
  gl::LayerStack coeffs;   // Coefficients and chroma.
  gl::LayerStack derived;  // Luminance PTM and normal, made on first non-default render.
  cv::Mat rgba;            // Readback staging (RGBA, the framebuffer's own format).
  GLuint fbo = 0;          // Offscreen target at the model's size, made on first use.
  GLuint fbo_colour = 0;
  RenderMode last_mode = RenderMode::kDefault;  // Of the last offscreen render (ReadBack).

  void Release() {  // Deletes whatever exists (0 names are ignored by GL).
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &fbo_colour);
    gl::DeleteStack(&derived);
    gl::DeleteStack(&coeffs);
    glDeleteVertexArrays(1, &vao);
    for (Program& p : programs) glDeleteProgram(p.id), p.id = 0;
    fbo = fbo_colour = vao = 0;
  }

  // The mode's program, built and its samplers assigned on first use: units u_coeffs0..
  // first, then u_derived0.. (BindTextures).
  const Program& ProgramFor(RenderMode mode, bool srgb) {
    Program& p = programs[ProgramIndex(mode, srgb)];
    if (p.id != 0) return p;
    p.id = gl::BuildProgram(gl::ModelVertexShader(),
                            gl::ModelFragmentShader(*model, per_texture, mode, srgb));
    auto loc = [&](const std::string& name) { return glGetUniformLocation(p.id, name.c_str()); };
    p.size = loc("u_size"), p.place = loc("u_place"), p.texels = loc("u_texels");
    p.w = loc("u_w"), p.wp = loc("u_wp"), p.half = loc("u_half");
    p.gain = loc("u_gain"), p.kd = loc("u_kd"), p.ks = loc("u_ks"), p.exponent = loc("u_exponent");
    glUseProgram(p.id);
    const int coeff_textures = gl::CoefficientTextures(*model, per_texture);
    for (int t = 0; t < coeff_textures; ++t) glUniform1i(loc("u_coeffs" + std::to_string(t)), t);
    for (int t = 0; t < gl::DerivedTextures(per_texture); ++t)
      glUniform1i(loc("u_derived" + std::to_string(t)), coeff_textures + t);
    glUniform2f(p.size, static_cast<float>(model->width), static_cast<float>(model->height));
    glUniform2i(p.texels, model->width, model->height);
    gl::Check("program setup");
    return p;
  }

  // Units as the constructor assigned them: coefficient textures, then derived ones (the
  // derived stack is empty, and its samplers unbound, until a derived mode is drawn).
  void BindTextures() const {
    int unit = 0;
    for (GLuint t : coeffs.textures)
      glActiveTexture(GL_TEXTURE0 + unit++), glBindTexture(GL_TEXTURE_2D_ARRAY, t);
    for (GLuint t : derived.textures)
      glActiveTexture(GL_TEXTURE0 + unit++), glBindTexture(GL_TEXTURE_2D_ARRAY, t);
    glActiveTexture(GL_TEXTURE0);
  }
};

GlRenderer::GlRenderer(const Model& model, const GlRendererOptions& options)
    : state_(std::make_unique<State>()) {
  try {
    Setup(model, options);
  } catch (...) {
    state_->Release();  // The context may live on (a test's, the viewer's): leave nothing.
    throw;
  }
}

void GlRenderer::Setup(const Model& model, const GlRendererOptions& options) {
  State& s = *state_;
  s.model = &model;
  if (model.width <= 0 || model.height <= 0) throw GlError("the model has no pixels");
  s.per_texture = gl::LayersPerTexture(model.width, model.height, options.max_texture_bytes);
  const int coeff_textures = gl::CoefficientTextures(model, s.per_texture);
  const int units = coeff_textures + gl::DerivedTextures(s.per_texture);
  GLint max_units = 0;
  glGetIntegerv(GL_MAX_TEXTURE_IMAGE_UNITS, &max_units);
  if (units > max_units)
    throw GlError(std::to_string(units) + " textures exceed GL_MAX_TEXTURE_IMAGE_UNITS " +
                  std::to_string(max_units) + " (raise max_texture_bytes)");
  s.ProgramFor(RenderMode::kDefault, false);  // Shader errors show at construction.
  glGenVertexArrays(1, &s.vao);  // Core profile draws need a vertex array, even an empty one.
  s.coeffs = gl::UploadCoefficients(model, s.per_texture);
}

GlRenderer::~GlRenderer() { state_->Release(); }

void GlRenderer::Draw(const RenderOptions& options, const GlPlacement& placement,
                      bool srgb_encode) {
  State& s = *state_;
  const Model& model = *s.model;
  if (options.mode != RenderMode::kDefault && s.derived.textures.empty())
    s.derived = gl::UploadDerived(model, s.per_texture);
  // The light's weights in double then float, exactly as RenderModel and RenderDerivedRow.
  const Eigen::Vector3d light = options.light_in_object.normalized();
  float w[kMaxLightWeights], wp[6];
  EvalLightWeights(model, light, w);
  EvalBasis(Basis::kPtm, light, wp);
  const Eigen::Vector3f half = (light.cast<float>() + Eigen::Vector3f(0, 0, 1)).normalized();
  const Program& p = s.ProgramFor(options.mode, srgb_encode);
  glUseProgram(p.id);
  glUniform4f(p.place, placement.scale_x, placement.scale_y, placement.offset_x,
              placement.offset_y);
  glUniform1fv(p.w, model.Learned() ? model.learned->Weights() : model.Terms(), w);
  glUniform1fv(p.wp, 6, wp);
  glUniform3f(p.half, half.x(), half.y(), half.z());
  glUniform1f(p.gain, static_cast<float>(options.diffuse_gain));
  glUniform1f(p.kd, static_cast<float>(options.specular_kd));
  glUniform1f(p.ks, static_cast<float>(options.specular_ks));
  glUniform1f(p.exponent, static_cast<float>(options.specular_exponent));
  s.BindTextures();
  glBindVertexArray(s.vao);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glBindVertexArray(0);
  gl::Check("draw");
}

void GlRenderer::RenderOffscreen(const RenderOptions& options) {
  State& s = *state_;
  const Model& model = *s.model;
  if (s.fbo == 0) {
    glGenTextures(1, &s.fbo_colour);
    glBindTexture(GL_TEXTURE_2D, s.fbo_colour);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, model.width, model.height, 0, GL_RGBA, GL_FLOAT,
                 nullptr);
    glGenFramebuffers(1, &s.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, s.fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, s.fbo_colour, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw GlError("the RGBA32F offscreen framebuffer is incomplete");
    gl::Check("offscreen framebuffer");
  }
  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo);
  glViewport(0, 0, model.width, model.height);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_DEPTH_TEST);
  Draw(options, OffscreenPlacement(model.width, model.height));
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  s.last_mode = options.mode;
}

void GlRenderer::ReadBack(cv::Mat* out) {
  State& s = *state_;
  const Model& model = *s.model;
  if (s.fbo == 0) throw GlError("ReadBack before any RenderOffscreen");
  // RenderModel's layout: grey models stay one channel in the default mode only.
  const int channels = s.last_mode == RenderMode::kDefault && model.factoring == Factoring::kRgb
                           ? model.channels
                           : 3;
  // Read RGBA, the framebuffer's own layout (Mesa copies it straight; RGB or RED readback
  // converts texel by texel, several times slower), then drop channels on the CPU.
  s.rgba.create(model.height, model.width, CV_32FC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, s.fbo);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  // Framebuffer row r holds model row r (OffscreenPlacement), so rows come top first.
  glReadPixels(0, 0, model.width, model.height, GL_RGBA, GL_FLOAT, s.rgba.data);
  if (channels == 1)
    cv::extractChannel(s.rgba, *out, 0);
  else
    cv::cvtColor(s.rgba, *out, cv::COLOR_RGBA2RGB);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl::Check("readback");
}

void GlRenderer::Render(const RenderOptions& options, cv::Mat* out) {
  RenderOffscreen(options);
  ReadBack(out);
}

void GlRenderer::Finish() { glFinish(); }

int GlRenderer::Layers() const { return gl::PackedLayers(*state_->model); }

int GlRenderer::Textures() const { return static_cast<int>(state_->coeffs.textures.size()); }

std::string GlRenderer::Describe() const {
  auto text = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  const Model& m = *state_->model;
  return text(GL_RENDERER) + ", OpenGL " + text(GL_VERSION) + "; " + std::to_string(Layers()) +
         " RGBA32F layers of " + std::to_string(m.width) + "x" + std::to_string(m.height) + " in " +
         std::to_string(Textures()) + " texture(s) (" + BasisName(m.basis) + ", " +
         FactoringName(m.factoring) + ")";
}

GlOffscreenRenderer::GlOffscreenRenderer(const Model& model)
    : context_(std::make_unique<EglContext>()), renderer_(std::make_unique<GlRenderer>(model)) {}

GlOffscreenRenderer::~GlOffscreenRenderer() {
  context_->MakeCurrent();
  renderer_.reset();  // GL objects go while their context is still alive and current.
}

void GlOffscreenRenderer::Render(const RenderOptions& options, cv::Mat* out) {
  context_->MakeCurrent();
  renderer_->Render(options, out);
}

std::string GlOffscreenRenderer::Describe() const {
  return context_->Describe() + ", " + renderer_->Describe();
}

}  // namespace ptm
