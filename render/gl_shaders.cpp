// The model shaders, as C++ raw strings. The fragment shader repeats model.cpp's EvalPixel and
// derived.cpp's RenderDerivedRow formula for formula, in the same float arithmetic; what does
// not depend on the light (basis weights aside) comes from textures or uniforms computed on
// the CPU by the CPU renderer's own functions.
#include <string>
#include <vector>

#include "render/gl_util.h"

namespace ptm::gl {
namespace {

constexpr const char* kVertexShader = R"(#version 330 core
// One quad covering the model's pixel rectangle, no vertex buffers: corners from gl_VertexID.
uniform vec2 u_size;    // Model width, height in pixels.
uniform vec4 u_place;   // clip = pixel * u_place.xy + u_place.zw (GlPlacement).
out vec2 v_pixel;       // (col, row) in model pixels; texel centres at +0.5.
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  v_pixel = corner * u_size;
  gl_Position = vec4(v_pixel * u_place.xy + u_place.zw, 0.0, 1.0);
}
)";

// Defines in front: TERMS, PLANES, CHANNELS, FACTORING (0 rgb, 1 malzbender, 2 length,
// 3 plane), LAYERS, CHROMA (index of chroma in the packed vector), MODE (0 default,
// 1 normals, 2 diffuse gain, 3 specular: one program per mode, because a uniform branch
// still costs llvmpipe both sides, masked), SRGB (0 or 1). Then this head, then the
// generated samplers and fetches (FetchCoefficients, FetchDerived), then the body.
constexpr const char* kFragmentHead = R"(
uniform ivec2 u_texels;            // Model width, height.
uniform float u_w[WEIGHTS];        // Weights of the light (EvalLightWeights on the CPU).
uniform float u_wp[6];             // PTM weights of the light (derived modes).
uniform vec3 u_half;               // normalize(light + (0, 0, 1)) (specular).
uniform float u_gain;              // Diffuse gain g.
uniform float u_kd;                // Specular: diffuse weight.
uniform float u_ks;                // Specular: specular weight.
uniform float u_exponent;          // Specular: Phong exponent.
in vec2 v_pixel;
out vec4 o_colour;

float c[LAYERS * 4];  // This pixel's packed vector: coefficient planes, then chroma, then coverage.
)";

constexpr const char* kFragmentBody = R"(

float Plane(int base) {  // sum_k coeff[base + k] w_k, in EvalPixel's order.
  float s = 0.0;
  for (int k = 0; k < TERMS; ++k) s += c[base + k] * u_w[k];
  return s;
}

vec3 Chroma() {
#if FACTORING != 0
  return vec3(c[CHROMA], c[CHROMA + 1], c[CHROMA + 2]);
#else
  return vec3(0.0);
#endif
}

vec3 Colour() {  // EvalPixel; a grey model's value repeated in g and b.
#if LEARNED == 1  // C_c = w_c0 + sum_k w_c(k+1) c_k, the same weights for every pixel.
  vec3 rgb;
  for (int ch = 0; ch < 3; ++ch) {
    int b = ch * (TERMS + 1);
    float s = u_w[b];
    for (int k = 0; k < TERMS; ++k) s += u_w[b + 1 + k] * c[k];
    rgb[ch] = s;
  }
  return rgb;
#elif FACTORING == 0 && CHANNELS == 1
  return vec3(Plane(0));
#elif FACTORING == 0
  return vec3(Plane(0), Plane(TERMS), Plane(2 * TERMS));
#elif FACTORING == 3
  vec3 p = Chroma();
  float l = Plane(0);
  return p + l * (l < 0.0 ? p : vec3(1.0) - p);
#else
  return Chroma() * Plane(0);
#endif
}

vec3 DiffuseGain(float a[6], vec3 n, vec3 rgb) {  // derived.cpp's DiffuseGain and ratio.
  float g = u_gain, nu = n.x, nv = n.y;
  float b[6];
  b[0] = g * a[0];
  b[1] = g * a[1];
  b[2] = g * a[2];
  b[3] = (1.0 - g) * (2.0 * a[0] * nu + a[2] * nv) + a[3];
  b[4] = (1.0 - g) * (2.0 * a[1] * nv + a[2] * nu) + a[4];
  b[5] = (1.0 - g) * (a[0] * nu * nu + a[1] * nv * nv + a[2] * nu * nv) + (a[3] - b[3]) * nu +
         (a[4] - b[4]) * nv + a[5];
  float plain = 0.0, boosted = 0.0;
  for (int k = 0; k < 6; ++k) {
    plain += a[k] * u_wp[k];
    boosted += b[k] * u_wp[k];
  }
#if FACTORING == 1 || FACTORING == 2
  return Chroma() * boosted;
#elif FACTORING == 3
  vec3 p = Chroma();  // The plane factoring's signed luminance reconstructs, not scales.
  return p + boosted * (boosted < 0.0 ? p : vec3(1.0) - p);
#else
  float ratio = abs(plain) > 1e-6 ? boosted / plain : 0.0;
  return rgb * ratio;
#endif
}

vec3 Specular(vec3 n, vec3 rgb) {
  float d = max(0.0, dot(n, u_half));
  float s = u_exponent == 0.0 ? 1.0 : pow(d, u_exponent);  // std::pow(0, 0) is 1.
#if FACTORING == 1 || FACTORING == 2
  float lum = Plane(0);
#else
  float lum = (rgb.r + rgb.g + rgb.b) / 3.0;
#endif
  return u_kd * rgb + u_ks * s * lum;
}

void main() {
  // Texel from the interpolated model pixel, never from gl_FragCoord (docs/rendering.md).
  ivec2 p = clamp(ivec2(floor(v_pixel)), ivec2(0), u_texels - 1);
#if MODE == 0
  FetchCoefficients(p);
  o_colour = vec4(Colour(), 1.0);
#else
  vec4 d0, d1, d2;  // (a0 a1 a2 a3) (a4 a5 nx ny) (nz): luminance PTM and normal.
  FetchDerived(p, d0, d1, d2);
  vec3 n = vec3(d1.z, d1.w, d2.x);
#if MODE == 1
  o_colour = vec4(0.5 * (n + 1.0), 1.0);
#else
  FetchCoefficients(p);
  vec3 rgb = Colour();
#if MODE == 2
  float a[6] = float[6](d0.x, d0.y, d0.z, d0.w, d1.x, d1.y);
  o_colour = vec4(DiffuseGain(a, n, rgb), 1.0);
#else
  o_colour = vec4(Specular(n, rgb), 1.0);
#endif
#endif
#endif
#if SRGB == 1  // RenderToImage's clamp and sRGB encoding, for a window showing a linear model.
  vec3 v = clamp(o_colour.rgb, 0.0, 1.0);
  o_colour.rgb = mix(12.92 * v, 1.055 * pow(v, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, v));
#elif SRGB == 2  // ... or its gamma.
  o_colour.rgb = pow(clamp(o_colour.rgb, 0.0, 1.0), vec3(1.0 / GAMMA));
#endif
#if COVERAGE >= 0  // An empty pixel (no photograph saw it): transparent, as RenderToImage writes it.
#if MODE == 1
  FetchCoefficients(p);
#endif
  if (c[COVERAGE] <= 0.0) o_colour = vec4(0.0);
#endif
}
)";

int ModeCode(RenderMode mode) {
  switch (mode) {
    case RenderMode::kDefault:
      return 0;
    case RenderMode::kNormals:
      return 1;
    case RenderMode::kDiffuseGain:
      return 2;
    case RenderMode::kSpecular:
      return 3;
  }
  return 0;
}

int FactoringCode(Factoring f) {
  switch (f) {
    case Factoring::kRgb:
      return 0;
    case Factoring::kMalzbender:
      return 1;
    case Factoring::kLength:
      return 2;
    case Factoring::kPlane:
      return 3;
  }
  return 0;
}

// Samplers `name`0.. for a stack of `layers` split `per_texture` to a texture, and the texel
// fetch of logical layer l as "texelFetch(nameT, ivec3(p, L), 0)" with literal T and L
// (GLSL 3.30 indexes sampler arrays only with constant expressions).
struct StackCode {
  std::string declarations;
  std::vector<std::string> fetches;  // One per logical layer.
};

StackCode Stack(const std::string& name, int layers, int per_texture) {
  StackCode code;
  for (int t = 0; t * per_texture < layers; ++t)
    code.declarations += "uniform sampler2DArray " + name + std::to_string(t) + ";\n";
  for (int l = 0; l < layers; ++l)
    code.fetches.push_back("texelFetch(" + name + std::to_string(l / per_texture) + ", ivec3(p, " +
                           std::to_string(l % per_texture) + "), 0)");
  return code;
}

std::string FetchFunctions(int coefficient_layers, int per_texture) {
  const StackCode coeffs = Stack("u_coeffs", coefficient_layers, per_texture);
  const StackCode derived = Stack("u_derived", kDerivedLayers, per_texture);
  std::string s = coeffs.declarations + derived.declarations;
  s += "void FetchCoefficients(ivec2 p) {\n  vec4 t;\n";
  for (int l = 0; l < coefficient_layers; ++l) {
    const std::string i = std::to_string(4 * l);
    s += "  t = " + coeffs.fetches[l] + ";\n  c[" + i + "] = t.x; c[" + i + " + 1] = t.y; c[" + i +
         " + 2] = t.z; c[" + i + " + 3] = t.w;\n";
  }
  s += "}\nvoid FetchDerived(ivec2 p, out vec4 d0, out vec4 d1, out vec4 d2) {\n";
  for (int l = 0; l < kDerivedLayers; ++l)
    s += "  d" + std::to_string(l) + " = " + derived.fetches[l] + ";\n";
  return s + "}\n";
}

}  // namespace

int CoefficientTextures(const Model& model, int per_texture) {
  return (PackedLayers(model) + per_texture - 1) / per_texture;
}

int DerivedTextures(int per_texture) { return (kDerivedLayers + per_texture - 1) / per_texture; }

int PackedFloats(const Model& model) {
  return static_cast<int>(model.FloatsPerPixel()) + (model.factoring == Factoring::kRgb ? 0 : 3) +
         (model.has_coverage ? 1 : 0);
}

int PackedLayers(const Model& model) { return (PackedFloats(model) + 3) / 4; }

std::string ModelVertexShader() { return kVertexShader; }

std::string ModelFragmentShader(const Model& model, int per_texture, RenderMode mode, bool srgb) {
  std::string s = "#version 330 core\n";
  s += "#define TERMS " + std::to_string(model.Terms()) + "\n";
  s += "#define LEARNED " + std::string(model.Learned() ? "1" : "0") + "\n";
  s += "#define WEIGHTS " + std::to_string(model.Learned() ? model.learned->Weights() : model.Terms()) + "\n";
  s += "#define PLANES " + std::to_string(model.CoeffPlanes()) + "\n";
  s += "#define CHANNELS " + std::to_string(model.channels) + "\n";
  s += "#define FACTORING " + std::to_string(FactoringCode(model.factoring)) + "\n";
  s += "#define LAYERS " + std::to_string(PackedLayers(model)) + "\n";
  s += "#define CHROMA " + std::to_string(model.FloatsPerPixel()) + "\n";
  // The coverage's index in the packed vector, after the chroma (-1: the model records none).
  const int coverage =
      static_cast<int>(model.FloatsPerPixel()) + (model.factoring == Factoring::kRgb ? 0 : 3);
  s += "#define COVERAGE " + std::to_string(model.has_coverage ? coverage : -1) + "\n";
  s += "#define MODE " + std::to_string(ModeCode(mode)) + "\n";
  // The re-encoding of a linear-light model: the sRGB curve (1) or a gamma (2), as the model's
  // encoding says (RenderToImage's Encoding::ToCode).
  const bool gamma = model.encoding.transfer == Transfer::kGamma;
  s += std::string("#define SRGB ") + (!srgb || model.encoding.IsLinear() ? "0" : gamma ? "2" : "1") + "\n";
  if (gamma) s += "#define GAMMA " + std::to_string(model.encoding.gamma) + "\n";
  return s + kFragmentHead + FetchFunctions(PackedLayers(model), per_texture) + kFragmentBody;
}

}  // namespace ptm::gl
