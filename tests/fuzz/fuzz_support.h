// What every libFuzzer harness shares: the input as a file, for readers that take a path, and
// the contract under test. A parser given any bytes must either return a valid result or throw
// ptm::Error (InputError, NumericalError) with a message naming the file; any other exception,
// a crash, a leak or undefined behaviour is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "capture/base/error.h"

namespace ptm::fuzz {

// A folder of this process's own under the temp dir (libFuzzer's -fork/-jobs run several).
inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("ptmkit_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the input to WorkDir()/<stem><extension>, replacing the previous one, and returns it.
inline std::filesystem::path WriteInput(const uint8_t* data, size_t size,
                                        const std::string& extension,
                                        const std::string& stem = "input") {
  const std::filesystem::path path = WorkDir() / (stem + extension);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();
  return path;
}

// Whether every attribute of an OpenEXR header claims no more bytes than the file holds.
// OpenEXR 3.1 allocates an attribute's claimed size (up to 2 GB) before it finds the file too
// short and throws, which the readers turn into an InputError (the regression_huge_attribute
// seeds). Without sanitizers that costs 0.1 s and no memory (the pages are never touched);
// under ASan 15 s, so such inputs would starve the run. The EXR harnesses skip them.
//
// With `origin_at_zero`, inputs whose data window starts left of column 0 are skipped too: the
// row reader's EXR path computes its slice base as `ptr - min.x * xs`, pointer overflow that
// UBSan aborts on (reported, capture/codecs/row_reader.cpp is not ours to change here); fuzz_image
// uses it until that is fixed.
inline bool ExrAttributesFit(const uint8_t* data, size_t size, bool origin_at_zero = false) {
  if (size < 8) return true;
  const bool multipart = (data[5] & 0x10) != 0;  // Version flag bit 12: one header per part.
  size_t at = 8;                                 // Magic and version.
  while (at < size) {
    while (at < size && data[at] != 0) {  // One header: attributes up to a NUL byte.
      const size_t name = at;
      // Name and type as OpenEXR reads them (Xdr::read): up to max + 1 bytes, ending early
      // after a NUL; names and types are at most 31 characters, 255 with long names.
      const size_t max = (data[5] & 0x04) ? 255 : 31;
      for (int strings = 0; strings < 2; ++strings)
        for (size_t n = 0; n <= max && at < size;)
          if (data[at++] == 0)
            break;
          else
            ++n;
      const bool window = at <= size && std::strncmp(reinterpret_cast<const char*>(data + name),
                                                     "dataWindow", size - name) == 0;
      if (at + 4 > size) return true;  // Truncated: OpenEXR fails without a large allocation.
      const uint32_t claimed = data[at] | (data[at + 1] << 8) | (data[at + 2] << 16) |
                               (static_cast<uint32_t>(data[at + 3]) << 24);
      at += 4;
      if (claimed > size - at) return false;
      if (origin_at_zero && window && claimed >= 4 && (data[at + 3] & 0x80)) return false;
      at += claimed;
    }
    ++at;  // The header's NUL; a multi-part file ends its headers with an empty one.
    if (!multipart || at >= size || data[at] == 0) return true;
  }
  return true;
}

// A broken promise: the reader accepted the input but returned something it documents it never
// returns. Aborts, so libFuzzer records the input.
[[noreturn]] inline void Violation(const char* what) {
  std::fprintf(stderr, "ptm fuzz: contract violated: %s\n", what);
  std::abort();
}

// The message of an accepted failure must name the file it was given.
inline void CheckMessage(const ptm::Error& e, const std::string& source) {
  if (std::string(e.what()).find(source) == std::string::npos) {
    std::fprintf(stderr, "ptm fuzz: message '%s' does not name '%s'\n", e.what(), source.c_str());
    std::abort();
  }
}

// Runs `parse`; ptm::Error naming `source` is an accepted outcome, anything else escapes
// (std::terminate: libFuzzer reports the input).
template <typename F>
void Parse(const std::string& source, F&& parse) {
  try {
    parse();
  } catch (const ptm::Error& e) {
    CheckMessage(e, source);
  }
}

}  // namespace ptm::fuzz
