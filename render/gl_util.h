// Internal to the GL renderer and the viewer: error checks, program building, the shader
// sources and the texture uploads. Includes libepoxy; never include it beside EGL headers.
#pragma once

#include <epoxy/gl.h>

#include <string>
#include <vector>

#include "model/model.h"
#include "render/cpu_render.h"

namespace ptm::gl {

// Throws GlError naming `what` and the GL error when glGetError reports one.
void Check(const std::string& what);

// Compiles and links a vertex + fragment program; throws GlError with the info log.
GLuint BuildProgram(const std::string& vertex_source, const std::string& fragment_source);

// Floats per pixel in the coefficient texture before padding: the coefficient planes, then
// chroma (factored models). Layers: that count over 4, rounded up.
int PackedFloats(const Model& model);
int PackedLayers(const Model& model);

// One logical stack of RGBA32F layers (width x height each) split over as many 2D array
// textures as needed to keep each within a byte budget: logical layer l lives in
// textures[l / per_texture], layer l % per_texture. (llvmpipe refuses textures over 1 GiB;
// a 4096^2 HSH-16 RGB model needs 13 layers of 256 MiB.)
struct LayerStack {
  std::vector<GLuint> textures;
  int layers = 0;       // Logical layers.
  int per_texture = 1;  // Layers per texture (the last may hold fewer).
};
// Layers per texture within `max_texture_bytes` (at least 1).
int LayersPerTexture(int width, int height, size_t max_texture_bytes);
void DeleteStack(LayerStack* stack);

// The model shaders. The fragment shader is specialised by #defines for the model's basis
// size, planes, channels, factoring (so loops unroll) and the mode, and its fetches generated
// for the split of both stacks into textures (samplers u_coeffs0.., u_derived0..).
std::string ModelVertexShader();
// `srgb`: clamp and sRGB-encode the output (RenderToImage's conversion, for windows).
std::string ModelFragmentShader(const Model& model, int per_texture, RenderMode mode, bool srgb);
int CoefficientTextures(const Model& model, int per_texture);  // Samplers u_coeffs0..
int DerivedTextures(int per_texture);                          // Samplers u_derived0..

// Coefficients then chroma: float i of a pixel's packed vector goes to logical layer i / 4,
// component i % 4; zero padded. Texture row r is model row r (top row first).
LayerStack UploadCoefficients(const Model& model, int per_texture);
// The light-independent per-pixel data the derived modes need, computed with derived.h's
// LuminancePtm and NormalFromPtm (the CPU renderer's own code, so normals match exactly):
// layer 0 = (a0, a1, a2, a3), layer 1 = (a4, a5, nx, ny), layer 2 = (nz, 0, 0, 0).
inline constexpr int kDerivedLayers = 3;
LayerStack UploadDerived(const Model& model, int per_texture);

}  // namespace ptm::gl
