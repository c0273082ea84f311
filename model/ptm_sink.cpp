#include "model/ptm_sink.h"

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/halves.h"

namespace ptm {
using namespace internal;

void PtmSink::Begin(const Model& shape) {
  CheckPtmShape(shape, format_, "PTM output");
  shape_ = shape;
  planes_ = shape.CoeffPlanes();
  scratch_ = RawFile::Scratch(scratch_dir_);
  band_coeffs_.clear();
  band_chroma_.clear();
  range_ = {};
  finite_ = true;
  writes_.Reset();
}

uint64_t PtmSink::HalvesOffset(int plane, int file_row) const {
  return ((static_cast<uint64_t>(plane) * shape_.height + file_row) * shape_.width) * 6 * sizeof(uint16_t);
}

uint64_t PtmSink::ColourOffset(int file_row) const {
  return HalvesOffset(planes_, 0) + static_cast<uint64_t>(file_row) * shape_.width * 3;
}

float* PtmSink::Coeffs(int row0, int rows) {
  const size_t w = shape_.width;
  band_row0_ = row0, band_rows_ = rows;
  writes_.StartBand(rows);
  band_coeffs_.resize(rows * w * shape_.FloatsPerPixel());
  band_halves_.resize(static_cast<size_t>(planes_) * rows * w * 6);
  if (format_ == PtmFormat::kLrgb) band_colour_.resize(rows * w * 3);
  return band_coeffs_.data();
}

float* PtmSink::Chroma(int, int rows) {
  if (shape_.factoring == Factoring::kRgb) return nullptr;
  band_chroma_.resize(static_cast<size_t>(rows) * shape_.width * 3);
  return band_chroma_.data();
}

void PtmSink::CommitRow(int, int r) {
  const int w = shape_.width, n = static_cast<int>(shape_.FloatsPerPixel());
  const bool lrgb = format_ == PtmFormat::kLrgb;
  thread_local std::vector<float> values, rounded;
  values.resize(static_cast<size_t>(w) * 6), rounded.resize(values.size());
  std::array<Range, 6> part{};
  bool ok = true;
  const size_t band_file_row = static_cast<size_t>(band_rows_ - 1 - r);  // Rows bottom to top.
  const float* a_row = band_coeffs_.data() + static_cast<size_t>(r) * w * n;
  const float* chroma_row = lrgb ? band_chroma_.data() + static_cast<size_t>(r) * w * 3 : nullptr;
  for (int c = 0; c < planes_; ++c) {
    if (lrgb) {
      for (int x = 0; x < w; ++x) {
        const float s = LrgbChromaScale(chroma_row + x * 3);
        for (int k = 0; k < 6; ++k) values[x * 6 + k] = s * a_row[static_cast<size_t>(x) * n + k];
      }
    } else {
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < 6; ++k) values[x * 6 + k] = a_row[static_cast<size_t>(x) * n + c * 6 + k];
    }
    uint16_t* dst = band_halves_.data() + ((static_cast<size_t>(c) * band_rows_ + band_file_row) * w) * 6;
    ToHalves(values.data(), values.size(), dst);
    FromHalves(dst, values.size(), rounded.data());
    // Ranges of the values as stored, in output units, as Write will quantise them; over 24
    // lanes (a multiple of the 6 terms and of the 8-float vector) so the loop vectorises.
    constexpr int kLanes = 24;
    float lo[kLanes] = {}, hi[kLanes] = {}, bad[kLanes] = {};
    const size_t count = rounded.size();
    size_t j0 = 0;
    for (; j0 + kLanes <= count; j0 += kLanes)
      for (int t = 0; t < kLanes; ++t) {
        const float u = rounded[j0 + t];
        bad[t] += std::abs(u) < kHalfMax ? 0.0f : 1.0f;  // NaN, Inf and half overflow count.
        lo[t] = std::min(lo[t], 255.0f * u);
        hi[t] = std::max(hi[t], 255.0f * u);
      }
    for (size_t j = j0; j < count; ++j) {
      const float u = rounded[j];
      ok &= std::abs(u) < kHalfMax;
      lo[j - j0] = std::min(lo[j - j0], 255.0f * u);
      hi[j - j0] = std::max(hi[j - j0], 255.0f * u);
    }
    for (int t = 0; t < kLanes; ++t) ok &= bad[t] == 0;
    for (int t = 0; t < kLanes; ++t)
      part[t % 6].lo = std::min(part[t % 6].lo, lo[t]), part[t % 6].hi = std::max(part[t % 6].hi, hi[t]);
  }
  if (lrgb) {
    uint8_t* colour = band_colour_.data() + band_file_row * w * 3;
    for (int x = 0; x < w; ++x) {
      const float s = LrgbChromaScale(chroma_row + x * 3);
      for (int c = 0; c < 3; ++c) {
        ok &= std::isfinite(chroma_row[x * 3 + c]);
        colour[x * 3 + c] = ToByte(255.0 * chroma_row[x * 3 + c] / s);
      }
    }
  }
  {
    std::lock_guard lock(mutex_);
    finite_ = finite_ && ok;
    for (int k = 0; k < 6; ++k) range_[k].lo = std::min(range_[k].lo, part[k].lo), range_[k].hi = std::max(range_[k].hi, part[k].hi);
  }
  // Whichever worker finishes the band's last row writes the band, usually while the other
  // still decodes the next one (the band's rows and the next band's decoding share a loop).
  writes_.RowCommitted([this] { WriteBand(); });
}

void PtmSink::WriteBand() {
  const int w = shape_.width, rows = band_rows_;
  // The band's file rows are contiguous in each plane: one write per plane.
  const int first_file_row = shape_.height - band_row0_ - rows;
  const size_t plane_bytes = static_cast<size_t>(rows) * w * 6 * sizeof(uint16_t);
  for (int c = 0; c < planes_; ++c)
    scratch_.WriteAt(HalvesOffset(c, first_file_row), band_halves_.data() + static_cast<size_t>(c) * rows * w * 6,
                     plane_bytes);
  if (format_ == PtmFormat::kLrgb)
    scratch_.WriteAt(ColourOffset(first_file_row), band_colour_.data(), band_colour_.size());
}

void PtmSink::Commit(int, int) {
  writes_.Check();
}

void PtmSink::Write(const std::filesystem::path& path) const {
  const std::string target = path.string();
  if (!finite_)
    throw InputError(target, "the fitted coefficients are not finite or exceed 65504 full scales (ill-conditioned lights?)");
  const std::array<Quantiser, 6> q = ChooseQuantisers(range_, target);
  const RowQuantiser quantise(q, range_);
  const int w = shape_.width, h = shape_.height;
  const size_t row_values = static_cast<size_t>(w) * 6;
  // Chunks of file rows read back, quantised and written at their offsets in parallel: the
  // planes are stored whole, one after the other, rows bottom to top, the scratch file's order.
  AtomicFile file(path);
  RawFile out = RawFile::Create(file.temp_path(), target);
  const std::string header = PtmHeaderText(w, h, format_, q);
  out.WriteAt(0, header.data(), header.size());
  constexpr int kChunkRows = 32;
  const int total_rows = planes_ * h, chunks = (total_rows + kChunkRows - 1) / kChunkRows;
  std::string error;
  std::mutex error_mutex;
  cv::parallel_for_(cv::Range(0, chunks), [&](const cv::Range& range) {
    thread_local std::vector<uint16_t> halves;
    thread_local std::vector<float> values;
    thread_local std::vector<uint8_t> bytes;
    halves.resize(kChunkRows * row_values), values.resize(row_values), bytes.resize(kChunkRows * row_values);
    try {
      for (int chunk = range.start; chunk < range.end; ++chunk) {
        const int fr0 = chunk * kChunkRows, rows = std::min(kChunkRows, total_rows - fr0);
        scratch_.ReadAt(HalvesOffset(0, fr0), halves.data(), rows * row_values * sizeof(uint16_t));
        for (int j = 0; j < rows; ++j) {
          FromHalves(halves.data() + j * row_values, row_values, values.data());
          for (float& v : values) v *= 255.0f;
          quantise.Quantise(values.data(), row_values, bytes.data() + j * row_values);
        }
        out.WriteAt(header.size() + static_cast<uint64_t>(fr0) * row_values, bytes.data(), rows * row_values);
      }
    } catch (const InputError& e) {
      std::lock_guard lock(error_mutex);
      error = e.what();
    }
  });
  if (!error.empty()) throw InputError(error);
  if (format_ == PtmFormat::kLrgb) {
    const uint64_t colour_start = header.size() + static_cast<uint64_t>(total_rows) * row_values;
    const size_t colour_row = static_cast<size_t>(w) * 3;
    std::vector<uint8_t> band(kChunkRows * colour_row);
    for (int fr0 = 0; fr0 < h; fr0 += kChunkRows) {
      const int rows = std::min(kChunkRows, h - fr0);
      scratch_.ReadAt(ColourOffset(fr0), band.data(), rows * colour_row);
      out.WriteAt(colour_start + static_cast<uint64_t>(fr0) * colour_row, band.data(), rows * colour_row);
    }
  }
  out.Close();
  file.Commit();
}

}  // namespace ptm
