#include "fit/band_stream.h"

#include <mutex>
#include <string>

#include "capture/base/error.h"

namespace ptm {

BandStream::BandStream(const std::vector<std::filesystem::path>& paths, cv::Size size, int type, int band_rows)
    : paths_(&paths), size_(size), type_(type), band_rows_(band_rows) {}

std::unique_ptr<RowReader> BandStream::Open(int i) const {
  const std::filesystem::path& path = (*paths_)[i];
  auto reader = OpenRowReader(path);
  if (reader->width() != size_.width || reader->height() != size_.height)
    throw InputError(path.string() + ": size " + std::to_string(reader->width()) + "x" +
                     std::to_string(reader->height()) + " differs from the first image's " +
                     std::to_string(size_.width) + "x" + std::to_string(size_.height));
  if (reader->type() != type_)
    throw InputError(path.string() + ": bit depth or channel count differs from the first image");
  return reader;
}

void BandStream::StartRecording(const std::filesystem::path& dir) {
  recording_ = RawFile::Scratch(dir);
  record_error_.clear();
  replay_ = false;
}

uint64_t BandStream::RecordOffset(int i, int row0) const {
  const uint64_t band_bytes = static_cast<uint64_t>(band_rows_) * size_.width * CV_ELEM_SIZE(type_);
  return (static_cast<uint64_t>(row0 / band_rows_) * paths_->size() + i) * band_bytes;
}

void BandStream::RecordImage(int i, const std::function<void(int, int, const cv::Mat&)>& visit) {
  std::unique_ptr<RowReader> reader = Open(i);
  cv::Mat band(band_rows_, size_.width, type_);
  for (int row0 = 0; row0 < size_.height; row0 += band_rows_) {
    const int rows = std::min(band_rows_, size_.height - row0);
    try {
      reader->ReadRows(rows, &band);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError((*paths_)[i].string(), e.what());
    }
    visit(row0, rows, band);
    {
      std::lock_guard lock(record_mutex_);
      if (!record_error_.empty() || !recording_.is_open()) continue;  // No recording, or it ended.
    }
    try {
      recording_.WriteAt(RecordOffset(i, row0), band.data, static_cast<size_t>(rows) * band.step[0]);
    } catch (const InputError& e) {
      std::lock_guard lock(record_mutex_);
      record_error_ = e.what();
    }
  }
}

bool BandStream::FinishRecording(std::string* reason) {
  replay_ = record_error_.empty() && recording_.is_open();
  if (!replay_) {
    if (reason) *reason = record_error_.empty() ? "nothing recorded" : record_error_;
    recording_ = RawFile();
  }
  return replay_;
}

void BandStream::Begin() {
  const std::vector<std::filesystem::path>& paths = *paths_;
  readers_.clear();
  readers_.resize(paths.size());
  next_row_.assign(paths.size(), 0);
  if (!replay_) {  // Replayed bands need no decoders.
    std::vector<std::string> errors(paths.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(paths.size())), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i) {
        try {
          readers_[i] = Open(i);
        } catch (const InputError& e) {
          errors[i] = e.what();
        }
      }
    });
    for (const std::string& e : errors)
      if (!e.empty()) throw InputError(e);
  }
  for (std::vector<cv::Mat>& slot : bands_)
    if (slot.size() != paths.size()) {
      slot.resize(paths.size());
      for (cv::Mat& band : slot) band.create(band_rows_, size_.width, type_);
    }
}

void BandStream::ReadImage(int i, int count, int slot) {
  if (replay_) {
    if (next_row_[i] + count > size_.height) throw InputError((*paths_)[i].string(), "read past the last row");
    cv::Mat& band = bands_[slot][i];
    recording_.ReadAt(RecordOffset(i, next_row_[i]), band.data, static_cast<size_t>(count) * band.step[0]);
    next_row_[i] += count;
    return;
  }
  try {
    readers_[i]->ReadRows(count, &bands_[slot][i]);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError((*paths_)[i].string(), e.what());
  }
}

void BandStream::End() { readers_.clear(); }

}  // namespace ptm
