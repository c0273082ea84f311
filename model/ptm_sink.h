// A fit streamed straight to a .ptm (PTM_1.2 RGB or LRGB): the sink keeps each coefficient as a
// 16-bit float in the file's own order (planes, rows bottom to top) and tracks every
// coefficient's range as the bands arrive; writing is one parallel pass of quantisation. The
// halves (151 MB for a 2048x2048 RGB fit, half the float model) go to an unlinked scratch file
// beside the output (capture/base/raw_file.h), not into memory: the process holds one band. The
// half's 11-bit significand puts each value within 2^-12 of a coefficient's largest magnitude,
// 1/16 of the byte step (range / 255) the file keeps: the bytes are those of the float model
// but for values within 1/16 step of a rounding boundary (tests/fit/ptm_sink_test.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "capture/base/raw_file.h"
#include "model/fit_sink.h"
#include "model/ptm_format.h"
#include "model/ptm_quantise.h"

namespace ptm {

class PtmSink : public FitSink {
 public:
  // The scratch file is created in `scratch_dir` (the output's directory, say) by Begin.
  explicit PtmSink(PtmFormat format, std::filesystem::path scratch_dir = std::filesystem::temp_directory_path())
      : format_(format), scratch_dir_(std::move(scratch_dir)) {}
  // Throws InputError when the fit's shape cannot be a .ptm of this format (CheckPtmShape).
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int row0, int rows) override;
  // Halves and ranges of one row, into the band; the band's last row writes it to the scratch file.
  void CommitRow(int row0, int r) override;
  void Commit(int row0, int rows) override;  // Reports a failed scratch write.
  // Writes the file atomically. Throws InputError naming it when the coefficients are not
  // finite, too large for a half (|a| > 65504 full scales), or span more than a PTM holds.
  void Write(const std::filesystem::path& path) const;

 private:
  uint64_t HalvesOffset(int plane, int file_row) const;  // Byte offset in the scratch file.
  uint64_t ColourOffset(int file_row) const;

  PtmFormat format_;
  std::filesystem::path scratch_dir_;
  Model shape_;
  int planes_ = 3;
  void WriteBand();

  int band_row0_ = 0, band_rows_ = 0;
  BandWrites writes_;  // The band's last committed row writes it.
  std::vector<float> band_coeffs_, band_chroma_;  // The band being finished.
  std::vector<uint16_t> band_halves_;  // Its halves, [plane][band file row][x][term].
  std::vector<uint8_t> band_colour_;   // Its LRGB chroma bytes, [band file row][x][RGB].
  // [plane][file row][x][term] halves, then [file row][x][RGB] LRGB chroma bytes.
  RawFile scratch_;
  std::array<internal::Range, 6> range_{};
  bool finite_ = true;
  std::mutex mutex_;
};

}  // namespace ptm
