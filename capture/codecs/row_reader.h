// The project's photograph decoders: sequential row access without decoding an image whole, so
// a fit can stream every image of a capture band by band. JPEG through libjpeg(-turbo), PNG
// through libpng (interlaced ones are decoded whole on the first read), TIFF through libtiff
// (strips), OpenEXR by scanline ranges. Rows come out as OpenCV's imread would give them: BGR
// order (or one grey channel), depth CV_8U, CV_16U or CV_32F. ReadImage (image_io.h) reads
// whole images through these; the binary does not link OpenCV's imgcodecs, whose GDAL plugin
// drags ~130 shared libraries into every start (docs/design-changes.md).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <opencv2/core.hpp>

namespace ptm {

// A Huffman-coded JPEG spends at least one bit on each 8x8 block (its DC code), so one byte of
// compressed data holds at most 8 * 64 pixels. A header claiming more is forged or the file is
// cut short; the JPEG reader refuses it before decoding (a 700-byte file claiming 60000x60000
// would otherwise cost 10 GB), and the PTM reader before allocating JPEG planes.
inline constexpr size_t kMaxJpegPixelsPerByte = 512;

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

// A JPEG held in memory (`size` bytes at `data`, which must outlive the reader); `name` names
// it in messages. `force_grey` decodes colour JPEGs to their luma (one channel).
std::unique_ptr<RowReader> OpenJpegMemory(const uint8_t* data, size_t size, const std::string& name,
                                          bool force_grey = false);

// The whole image, from a reader that has read no rows yet.
cv::Mat ReadAllRows(RowReader& reader);

}  // namespace ptm
