// A fit streamed to a native model (.exr, docs/formats.md): the file is opened at Begin and each
// finished band is written as its scanlines (uncompressed, increasing order), so the process
// holds two bands, never the float model (4.6 GB for a 6000x4000 HSH-16 fit). A band is written
// on a thread of its own while the fitter finishes the next into the other buffer. The file is
// the one WriteNativeModel writes for the same model, byte for byte
// (tests/fit/stream_sinks_test.cpp). It is written to a temporary beside the output and renamed
// by Finish: a fit that fails or is interrupted leaves no file.
#pragma once

#include <filesystem>
#include <future>
#include <memory>
#include <vector>

#include "model/fit_sink.h"

namespace ptm {

class AtomicFile;

class ExrSink : public FitSink {
 public:
  explicit ExrSink(std::filesystem::path path);
  ~ExrSink() override;
  // Creates the output's folder and the temporary file. Throws InputError naming the output
  // when it cannot.
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int row0, int rows) override;
  float* Coverage(int row0, int rows) override;
  void CommitRow(int, int) override {}
  // Starts writing the band's scanlines. Throws InputError naming the output when the previous
  // band's write failed (a full disk, say).
  void Commit(int row0, int rows) override;
  // Completes the file and renames it into place; after every row was committed.
  void Finish();

 private:
  void Wait();  // For the band being written; rethrows its error.

  std::filesystem::path path_;
  Model shape_;
  std::vector<float> coeffs_[2], chroma_[2],
      coverage_[2];                           // The band being finished and the one being written.
  int fill_ = 0;                              // Which of the two the fitter fills.
  std::unique_ptr<AtomicFile> file_;
  struct Output;  // The OpenEXR file (exr_sink.cpp), so that users need no OpenEXR headers.
  std::unique_ptr<Output> out_;
  std::future<void> writing_;
  int rows_written_ = 0;  // Rows handed to the writer.
};

}  // namespace ptm
