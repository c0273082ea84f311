// CHI .rti files with the HSH basis (formats.md): read and write, 4, 9 or 16 terms, 8-bit
// quantisation with per-term float scale and bias, rows top to bottom, CRLF-tolerant header.
//
// In memory an .rti becomes a Model with basis kHsh4/9/16, factoring kRgb (3 planes) and
// values normalised to 0..1 (the file's output range), value_max 255.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "model/model.h"

namespace ptm {

// Throws InputError naming the file: not an RTI, type other than HSH (3), terms other than
// 4/9/16, colours other than 3, bytes per element other than 1, sizes beyond the file.
Model ReadRti(const std::filesystem::path& path);
Model ReadRti(std::istream& in, const std::string& source, size_t size_limit);

// Writes an HSH .rti (the model must use an HSH basis and the rgb factoring with 3 channels).
// Scale and bias per term are chosen from the range of that term over all pixels and
// channels. Atomic for the path overload.
void WriteRti(const std::filesystem::path& path, const Model& model);
void WriteRti(std::ostream& out, const Model& model);

std::string DescribeRti(const std::filesystem::path& path);

// The model ReadRti would give, without its coefficients (empty vectors), from the header only
// (which is checked against the file's size as ReadRti checks it).
Model ReadRtiShape(const std::filesystem::path& path);

// The writer's parts, shared with the streaming sink (model/rti_sink.h) so both write the same bytes.
namespace internal {
// Throws InputError naming `target` when the shape (basis, factoring, channels, linear light)
// cannot be an .rti; coefficients are not looked at.
void CheckRtiShape(const Model& shape, const std::string& target);
// Each term's lowest and highest value over values laid out [pixel][colour][term].
struct RtiRanges {
  explicit RtiRanges(int terms);
  void Add(const float* a, size_t values);  // `values` a multiple of the terms.
  void Merge(const RtiRanges& other);
  std::vector<float> lo, hi;
};
// The file's scale per term (its bias is the range's lo). Throws when a range overflows a float.
std::vector<float> RtiScales(const RtiRanges& ranges, const std::string& target);
// Everything before the coefficient bytes: the text lines (CRLF), the scales and the biases.
std::string RtiHeaderText(int width, int height, const std::vector<float>& scale, const std::vector<float>& bias);
// `values` coefficients [pixel][colour][term] to the file's bytes.
void QuantiseRti(const float* a, size_t values, const std::vector<float>& scale, const std::vector<float>& bias,
                 uint8_t* out);
}  // namespace internal

}  // namespace ptm
