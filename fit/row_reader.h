// Sequential row access to a photograph without decoding it whole, so a fit can stream every
// image of a capture band by band: JPEG through libjpeg(-turbo), non-interlaced PNG through
// libpng, OpenEXR by scanline ranges. Other files (TIFF, interlaced PNG) are decoded whole by
// OpenCV and served from memory. Rows come out as OpenCV would give them: BGR order (or one
// grey channel), depth CV_8U, CV_16U or CV_32F.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

namespace ptm {

class RowReader {
 public:
  virtual ~RowReader() = default;
  int width() const { return width_; }
  int height() const { return height_; }
  int type() const { return type_; }  // CV_8UC3, CV_16UC1, CV_32FC3, ...
  const std::filesystem::path& path() const { return path_; }
  // Decodes the next `count` rows into rows 0..count-1 of `band` (allocated by the caller with
  // at least `count` rows, width() columns and type()). Throws InputError naming the file when
  // the data are corrupt or truncated, or when reading past the last row.
  virtual void ReadRows(int count, cv::Mat* band) = 0;

 protected:
  RowReader(std::filesystem::path path) : path_(std::move(path)) {}
  std::filesystem::path path_;
  int width_ = 0, height_ = 0, type_ = 0;
  int next_row_ = 0;
  void CheckRange(int count) const;  // Throws when next_row_ + count exceeds the height.
};

// Opens `path`, reading only the header where the format allows. Throws InputError naming the
// file when it is missing, not an image, or an unsupported variant.
std::unique_ptr<RowReader> OpenRowReader(const std::filesystem::path& path);

}  // namespace ptm
