// Reading and writing models by file extension: .exr (native), .ptm, .rti, and .json (the
// learned kinds' compact 8-bit form, model/compact_model.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "model/compact_model.h"
#include "model/model.h"
#include "model/ptm_format.h"

namespace ptm {

// Native model file: a multi-channel float OpenEXR holding the coefficients and chroma, with
// attributes naming the format, its version, basis, factoring, value range and light frame.
inline constexpr int kModelFormatVersion = 1;
Model ReadNativeModel(const std::filesystem::path& path);
void WriteNativeModel(const std::filesystem::path& path, const Model& model);

// Dispatches on the extension (.exr, .ptm, .rti, .json). Throws InputError for anything else.
Model ReadModel(const std::filesystem::path& path);

// The model ReadModel would give, without its coefficients (empty vectors): only the header is
// read. Throws as ReadModel does for a bad header.
Model ReadModelShape(const std::filesystem::path& path);
Model ReadNativeModelShape(const std::filesystem::path& path);
// The bytes ReadModel holds at its peak for this model: its floats (coefficients and chroma),
// plus the file's bytes for .ptm and .rti, whose readers decode from a copy in memory.
uint64_t ModelReadBytes(const Model& shape, const std::filesystem::path& path);

struct ModelWriteOptions {
  PtmFormat ptm_format = PtmFormat::kLrgb;  // For .ptm: LRGB or RGB.
  CompactWriteOptions compact;              // For .json (learned kinds only).
};
// Writes `model` in the format the extension names; the model must already be of a kind that
// format can hold (see WritePtm / WriteRti), else InputError says what to fit instead.
void WriteModel(const std::filesystem::path& path, const Model& model, const ModelWriteOptions& options);

// A human summary of any file ptm reads (models, manifests, .lp, images; for an image, also
// what its encoding tags say: capture/codecs/encoding_tags.h).
std::string DescribeFile(const std::filesystem::path& path);

}  // namespace ptm
