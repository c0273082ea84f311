#include "render/viewer_overlay.h"

#include <algorithm>

#include "render/gl_util.h"

namespace ptm {
namespace {

constexpr const char* kVertex = R"(#version 330 core
uniform vec4 u_rect;  // Clip-space x0, y0, x1, y1 of the widget's square.
out vec2 v_disc;      // -1..1 across the square, y up.
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  v_disc = corner * 2.0 - 1.0;
  gl_Position = vec4(mix(u_rect.xy, u_rect.zw, corner), 0.0, 1.0);
}
)";

// Local coordinates only (v_disc), never gl_FragCoord: see docs/rendering.md on Mesa's flip.
constexpr const char* kFragment = R"(#version 330 core
uniform vec2 u_light;   // (lu, lv) of the light.
uniform float u_pixel;  // One framebuffer pixel in v_disc units (for 1-pixel lines).
in vec2 v_disc;
out vec4 o_colour;
void main() {
  float r = length(v_disc);
  if (r > 1.0 + u_pixel) discard;
  vec4 colour = vec4(0.0, 0.0, 0.0, 0.45);
  float line = 1.5 * u_pixel;
  if (abs(r - 1.0) < line || abs(r - 0.5) < 0.5 * line) colour = vec4(0.8, 0.8, 0.8, 0.9);
  bool cross = abs(v_disc.x) < 0.5 * line || abs(v_disc.y) < 0.5 * line;
  if (cross && r < 1.0) colour = vec4(0.5, 0.5, 0.5, 0.7);
  float d = length(v_disc - u_light);
  if (d < 0.11) colour = vec4(1.0, 0.85, 0.2, 1.0);
  if (abs(d - 0.11) < line) colour = vec4(0.0, 0.0, 0.0, 1.0);
  o_colour = colour;
}
)";

}  // namespace

LightOverlay::LightOverlay() {
  program_ = gl::BuildProgram(kVertex, kFragment);
  glGenVertexArrays(1, &vao_);
  gl::Check("overlay setup");
}

LightOverlay::~LightOverlay() {
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(program_);
}

int LightOverlay::DiameterFor(int framebuffer_width, int framebuffer_height) {
  const int size = std::min(kSizePx, std::min(framebuffer_width, framebuffer_height) / 3);
  return size < 24 ? 0 : size;
}

void LightOverlay::Draw(int framebuffer_width, int framebuffer_height,
                        const Eigen::Vector3d& light) {
  const int size = DiameterFor(framebuffer_width, framebuffer_height);
  if (size == 0) return;
  auto clip_x = [&](double px) { return static_cast<float>(2 * px / framebuffer_width - 1); };
  auto clip_y = [&](double px) { return static_cast<float>(2 * px / framebuffer_height - 1); };
  glUseProgram(program_);
  glUniform4f(glGetUniformLocation(program_, "u_rect"), clip_x(kMarginPx), clip_y(kMarginPx),
              clip_x(kMarginPx + size), clip_y(kMarginPx + size));
  glUniform2f(glGetUniformLocation(program_, "u_light"), static_cast<float>(light.x()),
              static_cast<float>(light.y()));
  glUniform1f(glGetUniformLocation(program_, "u_pixel"), 2.0f / size);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glBindVertexArray(0);
  glDisable(GL_BLEND);
  gl::Check("overlay draw");
}

}  // namespace ptm
