#include "model/exr_sink.h"

#include <ImfOutputFile.h>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/native_exr.h"

namespace ptm {

struct ExrSink::Output {
  Imf::OutputFile file;
};

ExrSink::ExrSink(std::filesystem::path path) : path_(std::move(path)) {}

ExrSink::~ExrSink() {
  // The write in flight ends, and the OpenEXR file is closed, before the temporary is removed
  // (file_'s destructor).
  try {
    if (writing_.valid()) writing_.wait();
    out_.reset();
  } catch (...) {
  }
}

void ExrSink::Begin(const Model& shape) {
  internal::UseAllCores();
  if (shape.width <= 0 || shape.height <= 0) throw InputError(path_.string(), "model has no pixels");
  if (writing_.valid()) writing_.wait();
  shape_ = shape;
  out_.reset();
  EnsureDirectory(path_.parent_path());  // Only now that there is something to write.
  file_ = std::make_unique<AtomicFile>(path_);
  rows_written_ = 0;
  try {
    out_.reset(new Output{Imf::OutputFile(file_->temp_path().c_str(), internal::NativeModelHeader(shape))});
  } catch (const std::exception& e) {
    throw InputError(path_.string(), std::string("cannot write native model: ") + e.what());
  }
}

float* ExrSink::Coeffs(int, int rows) {
  coeffs_[fill_].resize(static_cast<size_t>(rows) * shape_.width * shape_.FloatsPerPixel());
  return coeffs_[fill_].data();
}

float* ExrSink::Chroma(int, int rows) {
  if (shape_.factoring == Factoring::kRgb) return nullptr;
  chroma_[fill_].resize(static_cast<size_t>(rows) * shape_.width * 3);
  return chroma_[fill_].data();
}

float* ExrSink::Coverage(int, int rows) {
  if (!shape_.has_coverage) return nullptr;
  coverage_[fill_].resize(static_cast<size_t>(rows) * shape_.width);
  return coverage_[fill_].data();
}

void ExrSink::Wait() {
  if (writing_.valid()) writing_.get();
}

void ExrSink::Commit(int row0, int rows) {
  if (row0 != rows_written_) throw InputError(path_.string(), "bands out of order for the native model writer");
  Wait();
  const int band = fill_;
  fill_ = 1 - fill_;
  rows_written_ += rows;
  writing_ = std::async(std::launch::async, [this, band, row0, rows] {
    try {
      out_->file.setFrameBuffer(internal::NativeModelRows(
          shape_, coeffs_[band].data(), chroma_[band].data(), coverage_[band].data(), row0, rows));
      out_->file.writePixels(rows);
    } catch (const std::exception& e) {
      throw InputError(path_.string(), std::string("cannot write native model: ") + e.what());
    }
  });
}

void ExrSink::Finish() {
  Wait();
  if (!out_ || rows_written_ != shape_.height)
    throw InputError(path_.string(), "native model incomplete: " + std::to_string(rows_written_) + " of " +
                                         std::to_string(shape_.height) + " rows written");
  try {
    out_.reset();  // Writes the line offsets and closes the file.
  } catch (const std::exception& e) {
    throw InputError(path_.string(), std::string("cannot write native model: ") + e.what());
  }
  file_->Commit();
}

}  // namespace ptm
