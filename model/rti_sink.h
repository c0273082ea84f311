// A fit streamed to an HSH .rti. The file's per-term scale and bias come before its bytes and
// depend on every pixel, so the sink keeps the coefficients (already in the file's order: rows
// top first, pixel, colour, term) as IEEE halves in an unlinked scratch file beside the output
// (capture/base/raw_file.h) and tracks each term's range of the kept values as the bands
// arrive; Write quantises the scratch file back chunk by chunk. A half keeps 11 significant
// bits, so it moves a coefficient by at most 1/8 of the file's 8-bit step (as PtmSink's
// halves; tests/fit/stream_sinks_test.cpp bounds it against WriteRti of the float model). The
// process holds one band; the scratch data lives in the page cache (2.3 GB for a 6000x4000
// HSH-16 fit, 4.6 GB as floats, the cost that made the .rti fit slow on fast machines).
#pragma once

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "capture/base/raw_file.h"
#include "model/fit_sink.h"
#include "model/rti_format.h"

namespace ptm {

class RtiSink : public FitSink {
 public:
  // The scratch file is created in `scratch_dir` (the output's directory, say) by Begin.
  explicit RtiSink(std::filesystem::path scratch_dir = std::filesystem::temp_directory_path())
      : scratch_dir_(std::move(scratch_dir)) {}
  // Throws InputError when the fit's shape cannot be an .rti (internal::CheckRtiShape).
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int, int) override { return nullptr; }
  // Ranges of one row; the band's last row writes the band to the scratch file.
  void CommitRow(int row0, int r) override;
  void Commit(int row0, int rows) override;  // Reports a failed scratch write.
  // Writes the file atomically. Throws InputError naming it when a coefficient is not finite
  // or a term spans more than a float holds.
  void Write(const std::filesystem::path& path) const;

 private:
  void WriteBand();
  size_t RowValues() const { return static_cast<size_t>(shape_.width) * shape_.FloatsPerPixel(); }

  std::filesystem::path scratch_dir_;
  Model shape_;
  int band_row0_ = 0, band_rows_ = 0;
  BandWrites writes_;  // The band's last committed row writes it.
  std::vector<float> band_;        // The band being finished, Model layout.
  std::vector<uint16_t> band_halves_;  // The same as halves, what the scratch file keeps.
  RawFile scratch_;                // [row][pixel][colour][term] halves.
  internal::RtiRanges ranges_{1};
  bool finite_ = true;
  std::mutex mutex_;
};

}  // namespace ptm
