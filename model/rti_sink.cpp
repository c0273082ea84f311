#include "model/rti_sink.h"

#include <cmath>
#include <opencv2/core.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/halves.h"

namespace ptm {

void RtiSink::Begin(const Model& shape) {
  internal::CheckRtiShape(shape, "RTI output");
  shape_ = shape;
  scratch_ = RawFile::Scratch(scratch_dir_);
  band_.clear();
  ranges_ = internal::RtiRanges(shape.Terms());
  finite_ = true;
  writes_.Reset();
}

float* RtiSink::Coeffs(int row0, int rows) {
  band_row0_ = row0, band_rows_ = rows;
  writes_.StartBand(rows);
  band_.resize(static_cast<size_t>(rows) * RowValues());
  band_halves_.resize(band_.size());
  return band_.data();
}

void RtiSink::CommitRow(int, int r) {
  const size_t n = RowValues();
  const size_t offset = static_cast<size_t>(r) * n;
  // The row as it is kept (halves), and its ranges as Write will quantise those values.
  internal::ToHalves(band_.data() + offset, n, band_halves_.data() + offset);
  thread_local std::vector<float> kept;
  kept.resize(n);
  internal::FromHalves(band_halves_.data() + offset, n, kept.data());
  const float* a = kept.data();
  internal::RtiRanges part(shape_.Terms());
  part.Add(a, n);
  // Summed, not branched, so the loop vectorises; any NaN or Inf (a half overflows to Inf
  // beyond 65504) leaves a non-finite sum.
  float sum = 0;
  for (size_t j = 0; j < n; ++j) sum += a[j] * 0.0f;
  {
    std::lock_guard lock(mutex_);
    ranges_.Merge(part);
    finite_ = finite_ && std::isfinite(sum);
  }
  // The band's last committed row writes it (BandWrites).
  writes_.RowCommitted([this] { WriteBand(); });
}

void RtiSink::WriteBand() {
  scratch_.WriteAt(static_cast<uint64_t>(band_row0_) * RowValues() * sizeof(uint16_t), band_halves_.data(),
                   band_halves_.size() * sizeof(uint16_t));
}

void RtiSink::Commit(int, int) {
  writes_.Check();
}

void RtiSink::Write(const std::filesystem::path& path) const {
  const std::string target = path.string();
  if (!finite_) throw InputError(target, "the model has non-finite coefficients");
  const std::vector<float> scale = internal::RtiScales(ranges_, target);
  const std::string header = internal::RtiHeaderText(shape_.width, shape_.height, scale, ranges_.lo);
  AtomicFile file(path);
  RawFile out = RawFile::Create(file.temp_path(), target);
  out.WriteAt(0, header.data(), header.size());
  // Chunks of rows read back, quantised and written at their offsets in parallel.
  constexpr int kChunkRows = 16;
  const size_t row_values = RowValues();
  const int chunks = (shape_.height + kChunkRows - 1) / kChunkRows;
  std::string error;
  std::mutex error_mutex;
  cv::parallel_for_(cv::Range(0, chunks), [&](const cv::Range& range) {
    thread_local std::vector<float> values;
    thread_local std::vector<uint16_t> halves;
    thread_local std::vector<uint8_t> bytes;
    values.resize(kChunkRows * row_values), halves.resize(values.size()), bytes.resize(values.size());
    try {
      for (int chunk = range.start; chunk < range.end; ++chunk) {
        const int r0 = chunk * kChunkRows, rows = std::min(kChunkRows, shape_.height - r0);
        const size_t count = rows * row_values;
        scratch_.ReadAt(static_cast<uint64_t>(r0) * row_values * sizeof(uint16_t), halves.data(),
                        count * sizeof(uint16_t));
        internal::FromHalves(halves.data(), count, values.data());
        internal::QuantiseRti(values.data(), count, scale, ranges_.lo, bytes.data());
        out.WriteAt(header.size() + static_cast<uint64_t>(r0) * row_values, bytes.data(), count);
      }
    } catch (const InputError& e) {
      std::lock_guard lock(error_mutex);
      error = e.what();
    }
  });
  if (!error.empty()) throw InputError(error);
  out.Close();
  file.Commit();
}

}  // namespace ptm
