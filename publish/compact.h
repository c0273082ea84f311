// The compact 8-bit form of a model (`ptmkit-compact`, docs/formats.md), which the web viewer
// reads tiled. Everything the viewer reads per pixel is a *plane*, stored as 8 bits:
//   value = byte / 255 * scale + bias
// Planes travel three to an image (its R, G and B); a *reconstruction* says how they combine:
//   1. a linear stage, out_j = sum_p plane_p * W[p][j](light), whose weights a named function
//      computes per light from data in the JSON ("basis": the polynomial's basis weights);
//   2. a combine step: "direct" (the outputs are the colour), "chroma_times_luminance"
//      (C = chroma * out_0) or "plane" (C = P + out_0 * (out_0 < 0 ? P : 1 - P)), as
//      model/model.h reconstructs;
//   3. the display transfer ("none", "srgb", "gamma G"): after a clamp to 0..1, the one step
//      that turns model values into display values.
// The derived modes read each pixel's luminance PTM through a constant linear map from planes
// (the coefficient planes through render/derived.cpp's 6 x T matrix, or dedicated planes) and
// its normal from three 16-bit planes (each a high and a low byte: specular's exponent turns
// an 8-bit normal's steps into visible rings).
#pragma once

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/model.h"

namespace ptm::publish {

inline constexpr int kCompactFormatVersion = 1;

enum class Combine { kDirect, kChromaTimesLuminance, kPlane };
std::string CombineName(Combine combine);  // "direct", "chroma_times_luminance", "plane".

struct CompactPlane {
  std::string name;     // "coeff.R.03", "coeff.L.00", "chroma.G", "normal.x", "coverage".
  double scale = 1.0;   // value = byte / 255 * scale + bias, or with a low plane
  double bias = 0.0;    //   (byte * 256 + low byte) / 65535 * scale + bias.
  int low = -1;         // The plane holding this one's low byte (16-bit planes), or -1.
  bool is_low = false;  // This plane is another's low byte (its own scale and bias unused).
};

struct CompactImage {
  std::string name;         // File stem: "planes_0", "normals", "coverage".
  std::string format;       // "jpg" or "png".
  std::vector<int> planes;  // Plane indices in its R, G, B (1 to 3; a grey image holds 1).
  int low_image = -1;       // The image of these planes' low bytes (16-bit planes), or -1.
};

// Linear stage, function "basis": output `output` gains plane `plane` times basis weight `term`.
struct BasisEntry {
  int plane = 0, output = 0, term = 0;
};
// A light-independent linear map: result[output] += weight * plane value.
struct LinearEntry {
  int plane = 0, output = 0;
  double weight = 0;
};

struct CompactLayout {
  int width = 0, height = 0;
  int channels = 3;                       // Colour channels shown: 1 (grey) or 3.
  double value_max = 255;                 // The model's full scale (informative: values are 0..1).
  std::string display_transfer = "none";  // "none" | "srgb" | "gamma G".
  Basis basis = Basis::kPtm;              // The weight function's basis.
  int outputs = 3;                        // Outputs of the linear stage.
  std::vector<BasisEntry> basis_entries;  // In the model's summation order.
  Combine combine = Combine::kDirect;
  std::array<int, 3> chroma_planes{-1, -1, -1};  // Factored models.
  std::vector<LinearEntry> luminance_ptm;        // Outputs 0..5: the PTM a0..a5.
  std::array<int, 3> normal_planes{-1, -1, -1};
  int coverage_plane = -1;  // A plane of 0 (empty) or 1 (valid), or -1: every pixel valid.
  std::vector<CompactPlane> planes;
  std::vector<CompactImage> images;
  int CoveredPlanes() const { return static_cast<int>(planes.size()); }
};

// The layout for `model` (scales and biases not yet set: PlaneRanges). Throws InputError
// naming `source` for a model the viewer cannot show.
CompactLayout LayoutFor(const Model& model, const std::string& source, bool with_coverage,
                        const std::string& tile_format);

// The display transfer a model needs: "srgb" for linear-light models, else "none".
std::string DisplayTransferFor(const Model& model);

// The JSON of the layout (format, format_version and every field above); `images_extra` is
// merged into each image's object (the site adds its DZI descriptor there).
nlohmann::json CompactJson(const CompactLayout& layout, const nlohmann::json& metadata);

// The reference reconstruction the viewer computes, from dequantised plane values:
// `plane_values[p]`, basis weights `w` of the light (EvalBasis, float). Writes the colour
// (layout.channels values in the default mode, before the display transfer).
void EvalCompactDefault(const CompactLayout& layout, const float* plane_values, const float* w,
                        float* colour);

// Applies the display transfer to a clamped value in 0..1.
float DisplayTransfer(const std::string& transfer, float value);

}  // namespace ptm::publish
