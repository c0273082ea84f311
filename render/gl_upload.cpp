// Texture uploads, band by band so the staging buffer stays small at 4096^2 and beyond.
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/derived.h"
#include "render/gl_context.h"
#include "render/gl_util.h"

namespace ptm::gl {
namespace {

constexpr size_t kBandBytes = size_t{64} << 20;  // Staging buffer per upload band.

// A band of rows of every layer, laid out as glTexSubImage3D reads it:
// [layer][row - start][col][4].
struct Band {
  float* data = nullptr;
  int start = 0;  // First model row.
  int rows = 0;   // Rows in this band.
  int width = 0;
  float* Texel(int layer, int row, int col) const {
    return data + ((static_cast<size_t>(layer) * rows + (row - start)) * width + col) * 4;
  }
};

// Creates an RGBA32F 2D array texture, width x height x layers, nearest filtering, no mips.
GLuint CreateArrayTexture(int width, int height, int layers) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D_ARRAY, texture);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAX_LEVEL, 0);
  glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA32F, width, height, layers, 0, GL_RGBA, GL_FLOAT,
               nullptr);
  if (glGetError() != GL_NO_ERROR) {
    glDeleteTextures(1, &texture);
    throw GlError("cannot allocate a " + std::to_string(width) + "x" + std::to_string(height) +
                  "x" + std::to_string(layers) + " RGBA32F texture (out of GPU memory?)");
  }
  return texture;
}

// Free GPU memory in bytes where the driver says (NVIDIA's GL_NVX_gpu_memory_info), else 0.
uint64_t FreeGpuMemory() {
  constexpr GLenum kCurrentAvailableVidmemNvx = 0x9049;  // In KiB.
  GLint count = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &count);
  for (GLint i = 0; i < count; ++i) {
    const char* name = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
    if (name && std::string(name) == "GL_NVX_gpu_memory_info") {
      GLint kib = 0;
      glGetIntegerv(kCurrentAvailableVidmemNvx, &kib);
      glGetError();
      return static_cast<uint64_t>(std::max(kib, 0)) * 1024;
    }
  }
  return 0;
}

// Allocates the stack's textures after checking the GL limits: the texture size, the layers,
// and the texture bytes against the GPU's free memory where the driver reports it.
LayerStack CreateStack(int width, int height, int layers, int per_texture) {
  GLint max_size = 0, max_layers = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  const uint64_t bytes = static_cast<uint64_t>(width) * height * layers * 4 * sizeof(float);
  const std::string textures = std::to_string(layers) + " RGBA32F layers of " + std::to_string(width) + "x" +
                               std::to_string(height) + " (" + std::to_string((bytes + (1u << 20) - 1) >> 20) +
                               " MiB)";
  if (width > max_size || height > max_size)
    throw GlError("model of " + std::to_string(width) + "x" + std::to_string(height) +
                  " pixels exceeds GL_MAX_TEXTURE_SIZE " + std::to_string(max_size) + " (it needs " + textures + ")",
                  kExitResources);
  if (std::min(per_texture, layers) > max_layers)
    throw GlError(std::to_string(layers) + " texture layers exceed GL_MAX_ARRAY_TEXTURE_LAYERS " +
                  std::to_string(max_layers), kExitResources);
  if (const uint64_t free = FreeGpuMemory(); free > 0 && bytes > free)
    throw GlError("the model needs " + textures + ", more than the GPU's " + std::to_string(free >> 20) +
                  " MiB free (GL_NVX_gpu_memory_info)", kExitResources);
  LayerStack stack;
  stack.layers = layers;
  stack.per_texture = std::max(1, per_texture);
  try {
    for (int first = 0; first < layers; first += stack.per_texture)
      stack.textures.push_back(
          CreateArrayTexture(width, height, std::min(stack.per_texture, layers - first)));
  } catch (...) {
    DeleteStack(&stack);
    throw;
  }
  return stack;
}

// Fills the stack band by band: fill(rows, band) is called in parallel over row ranges of
// the band and writes 4 floats per texel of every logical layer for those rows.
using BandFill = std::function<void(const cv::Range& rows, const Band& band)>;

void UploadBands(const LayerStack& stack, int width, int height, const BandFill& fill) {
  const size_t row_bytes = static_cast<size_t>(width) * 4 * sizeof(float) * stack.layers;
  const int band_rows =
      static_cast<int>(std::clamp<size_t>(kBandBytes / row_bytes, 1, static_cast<size_t>(height)));
  std::vector<float> staging(static_cast<size_t>(width) * 4 * band_rows * stack.layers);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  for (int start = 0; start < height; start += band_rows) {
    const Band band{staging.data(), start, std::min(band_rows, height - start), width};
    cv::parallel_for_(cv::Range(start, start + band.rows),
                      [&](const cv::Range& r) { fill(r, band); });
    glPixelStorei(GL_UNPACK_IMAGE_HEIGHT, band.rows);
    for (size_t t = 0; t < stack.textures.size(); ++t) {
      const int first = static_cast<int>(t) * stack.per_texture;
      glBindTexture(GL_TEXTURE_2D_ARRAY, stack.textures[t]);
      glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, start, 0, width, band.rows,
                      std::min(stack.per_texture, stack.layers - first), GL_RGBA, GL_FLOAT,
                      band.Texel(first, start, 0));
    }
  }
  glPixelStorei(GL_UNPACK_IMAGE_HEIGHT, 0);
  Check("texture upload");
}

}  // namespace

int LayersPerTexture(int width, int height, size_t max_texture_bytes) {
  const size_t layer_bytes = static_cast<size_t>(width) * height * 4 * sizeof(float);
  return static_cast<int>(std::clamp<size_t>(max_texture_bytes / layer_bytes, 1, 1 << 16));
}

void DeleteStack(LayerStack* stack) {
  if (!stack->textures.empty())
    glDeleteTextures(static_cast<GLsizei>(stack->textures.size()), stack->textures.data());
  stack->textures.clear();
}

LayerStack UploadCoefficients(const Model& model, int per_texture) {
  const int layers = PackedLayers(model);
  const size_t per_pixel = model.FloatsPerPixel();
  const bool factored = model.factoring != Factoring::kRgb;
  LayerStack stack = CreateStack(model.width, model.height, layers, per_texture);
  UploadBands(stack, model.width, model.height, [&](const cv::Range& rows, const Band& band) {
    // PackedFloats <= max(3 * 16 + 1, kMaxLearnedPlanes + 1) = 65 floats, 17 layers.
    float packed[4 * 17] = {};
    for (int r = rows.start; r < rows.end; ++r)
      for (int col = 0; col < model.width; ++col) {
        const size_t pixel = static_cast<size_t>(r) * model.width + col;
        std::copy_n(model.coeffs.data() + pixel * per_pixel, per_pixel, packed);
        if (factored) std::copy_n(model.chroma.data() + pixel * 3, 3, packed + per_pixel);
        if (model.has_coverage) packed[per_pixel + (factored ? 3 : 0)] = model.coverage[pixel];
        for (int l = 0; l < layers; ++l) std::copy_n(packed + 4 * l, 4, band.Texel(l, r, col));
      }
  });
  return stack;
}

LayerStack UploadDerived(const Model& model, int per_texture) {
  LayerStack stack = CreateStack(model.width, model.height, kDerivedLayers, per_texture);
  const Eigen::MatrixXf to_ptm = HshToPtmMatrix(model.basis);
  UploadBands(stack, model.width, model.height, [&](const cv::Range& rows, const Band& band) {
    for (int r = rows.start; r < rows.end; ++r)
      for (int col = 0; col < model.width; ++col) {
        float a[6];
        LuminancePtm(model, static_cast<size_t>(r) * model.width + col, to_ptm, a);
        const Eigen::Vector3f n = NormalFromPtm(a);
        const float values[4 * kDerivedLayers] = {a[0],  a[1],  a[2],  a[3], a[4], a[5],
                                                  n.x(), n.y(), n.z(), 0,    0,    0};
        for (int l = 0; l < kDerivedLayers; ++l)
          std::copy_n(values + 4 * l, 4, band.Texel(l, r, col));
      }
  });
  return stack;
}

}  // namespace ptm::gl
