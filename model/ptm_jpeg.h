// Private to the .ptm and .rti readers (not installed, not for other stages): a bounds-checked
// byte source over a stream, the PTM header, and the JPEG-PTM plane decoder (formats.md).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace ptm::internal {

// Reads a stream that holds at most `size_limit` bytes (the file size). Every read is checked
// against what is left first, so a header that claims more data than the file holds fails
// before anything is allocated. All failures throw InputError naming `source`.
class ByteReader {
 public:
  ByteReader(std::istream& in, std::string source, size_t size_limit);

  [[noreturn]] void Fail(const std::string& problem) const;
  const std::string& source() const { return source_; }
  size_t Remaining() const { return limit_ - consumed_; }

  // One header line without its '\n' (nor a '\r' before it). `what` names the line in
  // messages. A line longer than kMaxLine bytes means this is not a text header.
  static constexpr size_t kMaxLine = 4096;
  std::string Line(const std::string& what);
  // Exactly n bytes; fails (before allocating anything) when fewer are left.
  std::vector<uint8_t> Bytes(size_t n, const std::string& what);
  void Read(void* dst, size_t n, const std::string& what);
  // Fails unless at least n bytes are left.
  void Require(size_t n, const std::string& what) const;

 private:
  std::istream& in_;
  std::string source_;
  size_t limit_;
  size_t consumed_ = 0;
};

// Opens a model file for ByteReader; `size` receives its length. InputError when it cannot.
std::ifstream OpenModelFile(const std::filesystem::path& path, size_t* size);

// Whitespace-separated fields of a header line.
std::vector<std::string_view> SplitFields(std::string_view line);
// Whole-field parses (no trailing characters, no leading '+'); false when `field` is not one.
bool ParseInt64(std::string_view field, int64_t* value);
bool ParseDouble(std::string_view field, double* value);
// A line of exactly `count` integers in [lo, hi]; `what` names it in messages.
std::vector<int64_t> ParseIntLine(const ByteReader& in, const std::string& line, size_t count,
                                  int64_t lo, int64_t hi, const std::string& what);
std::vector<int64_t> ReadIntLine(ByteReader& in, size_t count, int64_t lo, int64_t hi,
                                 const std::string& what);

enum class PtmVariant { kRgb, kLrgb, kLum, kJpegRgb, kJpegLrgb };

struct PtmHeader {
  std::string version;      // "PTM_1.1" or "PTM_1.2".
  std::string format_name;  // As in the file, e.g. "PTM_FORMAT_JPEG_LRGB".
  PtmVariant variant = PtmVariant::kLrgb;
  int width = 0;
  int height = 0;
  std::array<double, 6> scale{};
  std::array<int64_t, 6> bias{};

  size_t Pixels() const { return static_cast<size_t>(width) * height; }
  bool Jpeg() const { return variant == PtmVariant::kJpegRgb || variant == PtmVariant::kJpegLrgb; }
  // Byte planes per pixel: 18 (RGB), 9 (LRGB), 6 (LUM).
  int Planes() const;
};

// Reads the common header (version to biases); rejects unsupported variants by name.
PtmHeader ReadPtmHeader(ByteReader& in);

// The JPEG-specific header lines that follow the biases.
struct JpegPlaneInfo {
  int transform = 0;   // 0 none, 1 plane inversion (of the reference).
  int order = 0;       // Step at which the plane is reconstructed.
  int reference = -1;  // Plane whose reconstructed values this one is coded against, or -1.
  size_t compressed_size = 0;
  size_t side_info_size = 0;
};
// Reads and validates the quality line and the seven lines of `planes` integers: transforms
// 0/1 only (2, motion compensation, is rejected), order a permutation, references ready in
// time, and every size within what is left of the file.
std::vector<JpegPlaneInfo> ReadJpegHeader(ByteReader& in, const PtmHeader& header);

// Decodes the planes that follow the JPEG header and reconstructs them in step order.
// Returns planes[p][i], i = file_row * width + col with file row 0 the image's bottom row, as
// RTIViewer computes them: values may exceed 255 (or, through an inverted reference above 255,
// stay negative), exactly as formats.md describes.
std::vector<std::vector<int32_t>> ReadJpegPlanes(ByteReader& in, const PtmHeader& header,
                                                 const std::vector<JpegPlaneInfo>& info);

// Width and height from a JPEG's SOF marker without decoding it; false when there is none.
bool JpegDimensions(const std::vector<uint8_t>& jpeg, int* width, int* height);

}  // namespace ptm::internal
