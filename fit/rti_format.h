// CHI .rti files with the HSH basis (formats.md): read and write, 4, 9 or 16 terms, 8-bit
// quantisation with per-term float scale and bias, rows top to bottom, CRLF-tolerant header.
//
// In memory an .rti becomes a Model with basis kHsh4/9/16, factoring kRgb (3 planes) and
// values normalised to 0..1 (the file's output range), value_max 255.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

#include "fit/model.h"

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

}  // namespace ptm
