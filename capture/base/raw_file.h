// A file read and written at explicit offsets (pread/pwrite), from several threads at once.
//
// RawFile::Scratch makes an unlinked temporary file for intermediate data too large to be
// worth holding in memory: the .ptm sink's half-float coefficients (151 MB for a 2048x2048 RGB
// PTM). Its data goes through the page cache from small reused buffers, so it never becomes
// fresh anonymous memory: on the sandboxed machines this project runs on, first-touching fresh
// pages costs 1.4 ms per MiB even with huge pages, against 0.3 ms per MiB for writing and
// reading the same bytes through a file (bench/README.md). The file has no name from the moment
// it exists (O_TMPFILE, or mkstemp then unlink where the file system lacks it), so nothing is
// left behind by a crash or an interrupt; the kernel drops its pages when it is closed.
//
// RawFile::Create opens a named file for writing (an AtomicFile's temporary, say), so that
// threads can write their parts of it in parallel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

namespace ptm {

class RawFile {
 public:
  RawFile() = default;
  // An unlinked file in `dir`. Throws InputError naming `dir` when that fails.
  static RawFile Scratch(const std::filesystem::path& dir);
  // Creates or truncates `path`; errors name `name` (the file the user asked for).
  static RawFile Create(const std::filesystem::path& path, const std::string& name);
  ~RawFile();
  RawFile(RawFile&& other) noexcept;
  RawFile& operator=(RawFile&& other) noexcept;
  RawFile(const RawFile&) = delete;
  RawFile& operator=(const RawFile&) = delete;

  bool is_open() const { return fd_ >= 0; }
  // Writes `bytes` at `offset`, growing the file; thread-safe for disjoint ranges. Throws
  // InputError naming the file when the write fails (a full disk, say).
  void WriteAt(uint64_t offset, const void* data, size_t bytes) const;
  // Reads `bytes` at `offset`; thread-safe. Throws InputError when they are not all there.
  void ReadAt(uint64_t offset, void* data, size_t bytes) const;
  // Closes the file, reporting a failed close (delayed write errors) as InputError.
  void Close();

 private:
  RawFile(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_ = -1;
  std::string name_;  // What errors name.
};

}  // namespace ptm
