// A fit streamed straight to a .ptm (PTM_1.2 RGB or LRGB): the sink keeps each coefficient as a
// 16-bit float in the file's own order (planes, rows bottom to top) and tracks every
// coefficient's range as the bands arrive, so a 2048x2048 fit holds 151 MB of halves instead of
// the 302 MB float model, and writing is one sequential pass of quantisation. The half's 11-bit
// significand puts each value within 2^-12 of a coefficient's largest magnitude, 1/16 of the
// byte step (range / 255) the file keeps: the bytes are those of the float model but for
// values within 1/16 step of a rounding boundary (tests/fit/ptm_sink_test.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <vector>

#include "fit/fit_sink.h"
#include "fit/large_buffer.h"
#include "fit/ptm_format.h"
#include "fit/ptm_quantise.h"

namespace ptm {

class PtmSink : public FitSink {
 public:
  explicit PtmSink(PtmFormat format) : format_(format) {}
  // Throws InputError when the fit's shape cannot be a .ptm of this format (CheckPtmShape).
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int row0, int rows) override;
  void Commit(int row0, int rows) override;
  // Writes the file atomically. Throws InputError naming it when the coefficients are not
  // finite, too large for a half (|a| > 65504 full scales), or span more than a PTM holds.
  void Write(const std::filesystem::path& path) const;

 private:
  using HalfBuffer = std::vector<uint16_t, LargeAllocator<uint16_t>>;
  PtmFormat format_;
  Model shape_;
  int planes_ = 3;
  std::vector<float> band_coeffs_, band_chroma_;  // The band being finished.
  HalfBuffer halves_;            // [plane][file row][x][term].
  std::vector<uint8_t> colour_;  // LRGB chroma bytes, [file row][x][RGB].
  std::array<internal::Range, 6> range_{};
  bool finite_ = true;
  std::mutex mutex_;
};

}  // namespace ptm
