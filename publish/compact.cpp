#include "publish/compact.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "capture/base/error.h"
#include "capture/codecs/srgb.h"
#include "render/derived.h"

namespace ptm::publish {
namespace {

std::string TwoDigits(int k) { return std::string(k < 10 ? "0" : "") + std::to_string(k); }

// The colour-channel names of the coefficient planes: R G B, Y for grey, L for factored.
std::vector<std::string> CoefficientPlaneNames(const Model& model) {
  if (model.factoring != Factoring::kRgb) return {"L"};
  if (model.channels == 1) return {"Y"};
  return {"R", "G", "B"};
}

int AddPlane(CompactLayout* layout, const std::string& name, double scale = 1, double bias = 0) {
  layout->planes.push_back({name, scale, bias});
  return static_cast<int>(layout->planes.size()) - 1;
}

// Coefficient and chroma planes three to an image in index order, in `tile_format`; the
// normal's high and low bytes in two images of their own and the coverage alone, all
// lossless: the specular mode raises n . h to the exponent (75), which turns a step of the
// normal into rings (measured, tests/publish: specular p99 16 levels with JPEG normals, 14 with
// 8-bit PNG ones).
void PackImages(CompactLayout* layout, const std::string& tile_format) {
  std::vector<int> pending;
  auto flush = [&](const std::string& name, const std::string& format) {
    if (!pending.empty()) layout->images.push_back({name, format, pending});
    pending.clear();
  };
  for (int p = 0; p < layout->CoveredPlanes(); ++p) {
    if (p == layout->coverage_plane || layout->planes[p].name.rfind("normal.", 0) == 0) continue;
    pending.push_back(p);
    if (pending.size() == 3) flush("planes_" + std::to_string(layout->images.size()), tile_format);
  }
  flush("planes_" + std::to_string(layout->images.size()), tile_format);
  pending.assign(layout->normal_planes.begin(), layout->normal_planes.end());
  flush("normals", "png");
  layout->images.back().low_image = static_cast<int>(layout->images.size());
  for (int p : layout->normal_planes) pending.push_back(layout->planes[p].low);
  flush("normals_low", "png");
  if (layout->coverage_plane >= 0) pending = {layout->coverage_plane}, flush("coverage", "png");
}

// The luminance PTM of render/derived.cpp's LuminancePtm as a linear map from the coefficient
// planes: a_i = sum_k M(i, k) * mean over planes of coeff[plane][k].
void AddLuminancePtm(const Model& model, CompactLayout* layout) {
  const Eigen::MatrixXf to_ptm = HshToPtmMatrix(model.basis);
  const int terms = model.Terms(), planes = model.CoeffPlanes();
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < terms; ++k)
      for (int p = 0; p < planes; ++p)
        if (to_ptm(i, k) != 0.0f)
          layout->luminance_ptm.push_back(
              {p * terms + k, i, static_cast<double>(to_ptm(i, k)) / planes});
}

}  // namespace

std::string CombineName(Combine combine) {
  switch (combine) {
    case Combine::kDirect:
      return "direct";
    case Combine::kChromaTimesLuminance:
      return "chroma_times_luminance";
    case Combine::kPlane:
      return "plane";
  }
  return "?";
}

std::string DisplayTransferFor(const Model& model) { return model.linear_light ? "srgb" : "none"; }

CompactLayout LayoutFor(const Model& model, const std::string& source, bool with_coverage,
                        const std::string& tile_format) {
  if (model.light_frame != "object")
    throw InputError(source, "light frame '" + model.light_frame +
                                 "': the viewer places lights in the object's frame only");
  if (model.channels != 1 && model.channels != 3)
    throw InputError(source, "the viewer shows grey or RGB models, not " +
                                 std::to_string(model.channels) + " channels");
  CompactLayout layout;
  layout.width = model.width;
  layout.height = model.height;
  layout.channels = model.factoring == Factoring::kRgb ? model.channels : 3;
  layout.value_max = model.value_max;
  layout.display_transfer = DisplayTransferFor(model);
  layout.basis = model.basis;
  const std::vector<std::string> names = CoefficientPlaneNames(model);
  layout.outputs = static_cast<int>(names.size());
  for (int p = 0; p < layout.outputs; ++p)
    for (int k = 0; k < model.Terms(); ++k)
      layout.basis_entries.push_back(
          {AddPlane(&layout, "coeff." + names[p] + "." + TwoDigits(k)), p, k});
  switch (model.factoring) {
    case Factoring::kRgb:
      layout.combine = Combine::kDirect;
      break;
    case Factoring::kMalzbender:
    case Factoring::kLength:
      layout.combine = Combine::kChromaTimesLuminance;
      break;
    case Factoring::kPlane:
      layout.combine = Combine::kPlane;
      break;
  }
  if (model.factoring != Factoring::kRgb)
    for (int c = 0; c < 3; ++c)
      layout.chroma_planes[c] = AddPlane(&layout, std::string("chroma.") + "RGB"[c]);
  AddLuminancePtm(model, &layout);
  // Normals are unit vectors: (n + 1) / 2 in the byte, the same scale for every model.
  for (int c = 0; c < 3; ++c)
    layout.normal_planes[c] = AddPlane(&layout, std::string("normal.") + "xyz"[c], 2, -1);
  for (int c = 0; c < 3; ++c) {
    const int low = AddPlane(&layout, std::string("normal.") + "xyz"[c] + ".low");
    layout.planes[low].is_low = true;
    layout.planes[layout.normal_planes[c]].low = low;
  }
  if (with_coverage) layout.coverage_plane = AddPlane(&layout, "coverage");
  PackImages(&layout, tile_format);
  return layout;
}

nlohmann::json CompactJson(const CompactLayout& layout, const nlohmann::json& metadata) {
  using nlohmann::json;
  json planes = json::array(), images = json::array(), entries = json::array(), lum = json::array();
  for (const CompactPlane& p : layout.planes) {
    json plane = {{"name", p.name}, {"scale", p.scale}, {"bias", p.bias}};
    if (p.low >= 0) plane["low"] = p.low;
    planes.push_back(plane);
  }
  for (const CompactImage& i : layout.images)
    images.push_back({{"name", i.name}, {"format", i.format}, {"planes", i.planes}});
  for (const BasisEntry& e : layout.basis_entries) entries.push_back({e.plane, e.output, e.term});
  for (const LinearEntry& e : layout.luminance_ptm) lum.push_back({e.plane, e.output, e.weight});
  json reconstruction = {
      {"linear",
       {{"outputs", layout.outputs},
        {"weights",
         {{"function", "basis"}, {"basis", BasisName(layout.basis)}, {"entries", entries}}}}},
      {"combine", CombineName(layout.combine)}};
  if (layout.combine != Combine::kDirect) reconstruction["chroma_planes"] = layout.chroma_planes;
  json out = {
      {"format", "ptmkit-compact"},
      {"format_version", kCompactFormatVersion},
      {"width", layout.width},
      {"height", layout.height},
      {"channels", layout.channels},
      {"value_max", layout.value_max},
      {"display_transfer", layout.display_transfer},
      {"planes", planes},
      {"images", images},
      {"reconstruction", reconstruction},
      {"derived", {{"luminance_ptm", {{"entries", lum}}}, {"normal_planes", layout.normal_planes}}},
      {"coverage_plane", layout.coverage_plane < 0 ? json(nullptr) : json(layout.coverage_plane)},
      {"metadata", metadata}};
  return out;
}

void EvalCompactDefault(const CompactLayout& layout, const float* v, const float* w,
                        float* colour) {
  float out[3] = {0, 0, 0};
  for (const BasisEntry& e : layout.basis_entries) out[e.output] += v[e.plane] * w[e.term];
  if (layout.combine == Combine::kDirect) {
    for (int c = 0; c < layout.outputs; ++c) colour[c] = out[c];
    return;
  }
  const float l = out[0];
  for (int c = 0; c < 3; ++c) {
    const float p = v[layout.chroma_planes[c]];
    colour[c] = layout.combine == Combine::kPlane ? p + l * (l < 0 ? p : 1.0f - p) : p * l;
  }
}

float DisplayTransfer(const std::string& transfer, float value) {
  const float v = std::clamp(value, 0.0f, 1.0f);
  if (transfer == "srgb") return LinearToSrgb(v);
  if (transfer.rfind("gamma ", 0) == 0)
    return std::pow(v, 1.0f / std::strtof(transfer.c_str() + 6, nullptr));
  return v;
}

}  // namespace ptm::publish
