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

void BandStream::Begin() {
  const std::vector<std::filesystem::path>& paths = *paths_;
  readers_.clear();
  readers_.resize(paths.size());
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
  for (std::vector<cv::Mat>& slot : bands_)
    if (slot.size() != paths.size()) {
      slot.resize(paths.size());
      for (cv::Mat& band : slot) band.create(band_rows_, size_.width, type_);
    }
}

void BandStream::ReadImage(int i, int count, int slot) {
  try {
    readers_[i]->ReadRows(count, &bands_[slot][i]);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError((*paths_)[i].string(), e.what());
  }
}

void BandStream::Read(int count) {
  std::vector<std::string> errors(readers_.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(readers_.size())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      try {
        ReadImage(i, count, 0);
      } catch (const InputError& e) {
        errors[i] = e.what();
      }
    }
  });
  for (const std::string& e : errors)
    if (!e.empty()) throw InputError(e);
}

void BandStream::End() { readers_.clear(); }

}  // namespace ptm
