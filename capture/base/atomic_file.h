// Outputs are written to a temporary file beside the target and renamed into place, so an
// interrupted stage never leaves a half-written file that make (or a person) would trust. An
// interrupt (SIGINT, SIGTERM, SIGHUP) removes the temporaries in flight before the process dies
// of it, so none is left behind either.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

namespace ptm {

// A temporary file beside `target`; Commit() renames it into place, the destructor removes it
// when Commit() was never called (an exception, an early return).
class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Path of the temporary file, with the target's extension so extension-sniffing writers
  // (OpenCV, OpenEXR) pick the right format.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void Commit();  // Throws InputError when the rename fails.

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
  int slot_ = -1;  // In the signal handler's table of temporaries (atomic_file.cpp).
};

// Writes `contents` to `target` atomically. Throws InputError naming the file on failure.
void WriteFileAtomic(const std::filesystem::path& target, std::string_view contents);

// Opens a binary stream on a temporary file, calls `write`, checks the stream and renames.
void WriteStreamAtomic(const std::filesystem::path& target,
                       const std::function<void(std::ostream&)>& write);

// Writes an image through a temporary file, the format by extension (capture/codecs/image_write.cpp):
// .png (8/16-bit grey, BGR, BGRA), .jpg/.jpeg (8-bit grey or BGR, at `jpeg_quality`), .exr
// (float). Throws InputError naming the file for an unsupported combination or a failed write.
void WriteImageAtomic(const std::filesystem::path& target, const cv::Mat& image, int jpeg_quality = 95);

// Creates `dir` (and parents); throws InputError naming it when that fails.
void EnsureDirectory(const std::filesystem::path& dir);

}  // namespace ptm
