// A fit streamed to a native model (.exr, docs/formats.md): the file is opened at Begin and each
// finished band is written as its scanlines (uncompressed, increasing order), so the process
// holds one band, never the float model (4.6 GB for a 6000x4000 HSH-16 fit). The file is the
// one WriteNativeModel writes for the same model, byte for byte (tests/fit/stream_sinks_test.cpp).
// It is written to a temporary beside the output and renamed by Finish: a fit that fails or is
// interrupted leaves no file.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "fit/fit_sink.h"


namespace ptm {

class AtomicFile;

class ExrSink : public FitSink {
 public:
  explicit ExrSink(std::filesystem::path path);
  ~ExrSink() override;
  // Creates the temporary file. Throws InputError naming the output when it cannot.
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int row0, int rows) override;
  void CommitRow(int, int) override {}
  // Writes the band's scanlines. Throws InputError naming the output (a full disk, say).
  void Commit(int row0, int rows) override;
  // Completes the file and renames it into place; after every row was committed.
  void Finish();

 private:
  std::filesystem::path path_;
  Model shape_;
  std::vector<float> band_coeffs_, band_chroma_;
  std::unique_ptr<AtomicFile> file_;
  struct Output;  // The OpenEXR file (exr_sink.cpp), so that users need no OpenEXR headers.
  std::unique_ptr<Output> out_;
  int rows_written_ = 0;
};

}  // namespace ptm
