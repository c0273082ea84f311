// HP PTM 1.1/1.2 files (formats.md): readers for RGB, LRGB, LUM, JPEG_RGB and JPEG_LRGB
// (plane inversion, plane references, side information); writers for RGB and LRGB 1.2
// exactly as RTIViewer needs them.
//
// In memory a PTM becomes a Model with basis kPtm and values normalised to 0..1
// (coefficients / 255, colours / 255), value_max 255:
//   LRGB / JPEG_LRGB -> factoring kMalzbender, chroma = rgb/255, one luminance plane
//   RGB / JPEG_RGB   -> factoring kRgb, three planes
//   LUM              -> factoring kRgb, channels 1
// Rows are stored bottom to top in the file and top to bottom in the Model.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

#include "model/model.h"

namespace ptm {

enum class PtmFormat { kLrgb, kRgb };

// Reads any supported variant. Bounds-checks every header field against the file size before
// allocating; throws InputError naming the file and the problem (truncated, unknown format,
// unsupported variant such as PTM_FORMAT_PTM_LUT, bad scales, ...).
Model ReadPtm(const std::filesystem::path& path);
Model ReadPtm(std::istream& in, const std::string& source, size_t size_limit);

// Writes PTM_1.2 RGB or LRGB, uncompressed. The model must use the PTM basis; LRGB needs the
// malzbender or length factoring (C = chroma * L), RGB the rgb factoring with 3 channels.
// Per coefficient plane, scale and integer bias are chosen from the plane's range so the
// bytes span 0..255 with coefficients in 0..255 output units. Atomic for the path overload.
// Throws InputError when the model cannot be stored in the requested format.
void WritePtm(const std::filesystem::path& path, const Model& model, PtmFormat format);
void WritePtm(std::ostream& out, const Model& model, PtmFormat format);

// One-line description of a .ptm header ("PTM_1.2 PTM_FORMAT_JPEG_LRGB 512x512") without
// decoding the coefficients; throws InputError like ReadPtm.
std::string DescribePtm(const std::filesystem::path& path);

// The model ReadPtm would give, without its coefficients (empty vectors), from the header only.
Model ReadPtmShape(const std::filesystem::path& path);

}  // namespace ptm
