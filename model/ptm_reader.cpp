// Reading HP PTM 1.1 / 1.2 files (formats.md) into a Model. The byte source and header parser
// here are shared with the JPEG-PTM decoder (ptm_jpeg.cpp) and the .rti reader.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>

#include "capture/base/error.h"
#include "model/ptm_format.h"
#include "model/ptm_jpeg.h"

namespace ptm {
namespace internal {

ByteReader::ByteReader(std::istream& in, std::string source, size_t size_limit)
    : in_(in), source_(std::move(source)), limit_(size_limit) {}

void ByteReader::Fail(const std::string& problem) const { throw InputError(source_, problem); }

std::string ByteReader::Line(const std::string& what) {
  std::string line;
  while (true) {
    if (consumed_ >= limit_) Fail("truncated header: the file ends in " + what);
    const int c = in_.get();
    if (c == std::char_traits<char>::eof()) Fail("truncated header: the file ends in " + what);
    ++consumed_;
    if (c == '\n') break;
    if (line.size() >= kMaxLine) Fail("not a valid header: " + what + " is not a text line");
    line.push_back(static_cast<char>(c));
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

void ByteReader::Require(size_t n, const std::string& what) const {
  if (n > Remaining())
    Fail("truncated: " + what + " needs " + std::to_string(n) + " bytes, only " +
         std::to_string(Remaining()) + " are left");
}

void ByteReader::Read(void* dst, size_t n, const std::string& what) {
  Require(n, what);
  char* out = static_cast<char*>(dst);
  size_t done = 0;
  while (done < n) {  // Chunked so a stream's streamsize never overflows.
    const size_t chunk = std::min<size_t>(n - done, size_t{1} << 30);
    in_.read(out + done, static_cast<std::streamsize>(chunk));
    const size_t got = static_cast<size_t>(in_.gcount());
    done += got;
    if (got < chunk) break;
  }
  consumed_ += done;
  if (done < n) Fail("truncated: the file ends in " + what);
}

std::vector<uint8_t> ByteReader::Bytes(size_t n, const std::string& what) {
  Require(n, what);  // Before allocating.
  std::vector<uint8_t> bytes(n);
  Read(bytes.data(), n, what);
  return bytes;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) fields.push_back(line.substr(i, j - i));
    i = j;
  }
  return fields;
}

bool ParseInt64(std::string_view field, int64_t* value) {
  const char* end = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  return ec == std::errc() && ptr == end && !field.empty();
}

bool ParseDouble(std::string_view field, double* value) {
  const char* end = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  return ec == std::errc() && ptr == end && !field.empty();
}

std::vector<int64_t> ParseIntLine(const ByteReader& in, const std::string& line, size_t count,
                                  int64_t lo, int64_t hi, const std::string& what) {
  const std::vector<std::string_view> fields = SplitFields(line);
  if (fields.size() != count)
    in.Fail(what + ": expected " + std::to_string(count) + " integers, found " +
            std::to_string(fields.size()) + " fields");
  std::vector<int64_t> values(count);
  for (size_t i = 0; i < count; ++i) {
    if (!ParseInt64(fields[i], &values[i]))
      in.Fail(what + ": '" + std::string(fields[i].substr(0, 40)) + "' is not an integer");
    if (values[i] < lo || values[i] > hi)
      in.Fail(what + ": " + std::to_string(values[i]) + " is outside " + std::to_string(lo) + ".." +
              std::to_string(hi));
  }
  return values;
}

std::vector<int64_t> ReadIntLine(ByteReader& in, size_t count, int64_t lo, int64_t hi,
                                 const std::string& what) {
  return ParseIntLine(in, in.Line(what), count, lo, hi, what);
}

int PtmHeader::Planes() const {
  switch (variant) {
    case PtmVariant::kRgb:
    case PtmVariant::kJpegRgb:
      return 18;
    case PtmVariant::kLrgb:
    case PtmVariant::kJpegLrgb:
      return 9;
    case PtmVariant::kLum:
      return 6;
  }
  return 0;
}

namespace {

// Largest |scale| and |bias| accepted: real files use scales near 0.1..10 and biases 0..255;
// these bounds keep every dequantised value far inside float range.
constexpr double kMaxScale = 1e6;
constexpr int64_t kMaxBias = 1000000;

PtmVariant ParseVariant(const ByteReader& in, const std::string& name) {
  if (name == "PTM_FORMAT_RGB") return PtmVariant::kRgb;
  if (name == "PTM_FORMAT_LRGB") return PtmVariant::kLrgb;
  if (name == "PTM_FORMAT_LUM") return PtmVariant::kLum;
  if (name == "PTM_FORMAT_JPEG_RGB") return PtmVariant::kJpegRgb;
  if (name == "PTM_FORMAT_JPEG_LRGB") return PtmVariant::kJpegLrgb;
  if (name == "PTM_FORMAT_PTM_LUT" || name == "PTM_FORMAT_PTM_C_LUT" ||
      name == "PTM_FORMAT_JPEGLS_RGB" || name == "PTM_FORMAT_JPEGLS_LRGB")
    in.Fail(name +
            " is not supported (no viewer implements it); convert the file to "
            "PTM_FORMAT_LRGB, PTM_FORMAT_RGB or a JPEG variant");
  in.Fail("unknown PTM format '" + name.substr(0, 80) + "'");
}

// Width and height: each on its own line as the spec says, or both on one line (tolerated).
void ReadSize(ByteReader& in, PtmHeader* h) {
  constexpr int64_t kMaxSide = std::numeric_limits<int>::max();
  std::string line = in.Line("the width");
  std::vector<std::string_view> fields = SplitFields(line);
  std::string second;
  if (fields.size() == 1) {
    second = in.Line("the height");
    std::vector<std::string_view> more = SplitFields(second);
    if (more.size() != 1) in.Fail("the height line must hold one integer");
    fields.push_back(more[0]);
  } else if (fields.size() != 2) {
    in.Fail("expected the width and height after the format line");
  }
  int64_t size[2];
  for (int i = 0; i < 2; ++i) {
    if (!ParseInt64(fields[i], &size[i]) || size[i] < 1 || size[i] > kMaxSide)
      in.Fail(std::string(i == 0 ? "width" : "height") + " '" + std::string(fields[i]) +
              "' is not a positive integer");
  }
  h->width = static_cast<int>(size[0]);
  h->height = static_cast<int>(size[1]);
}

void ReadScalesAndBiases(ByteReader& in, PtmHeader* h) {
  const std::string line = in.Line("the scales");
  const std::vector<std::string_view> fields = SplitFields(line);
  if (fields.size() != 6)
    in.Fail("expected 6 scales, found " + std::to_string(fields.size()) + " fields");
  for (int k = 0; k < 6; ++k) {
    if (!ParseDouble(fields[k], &h->scale[k]))
      in.Fail("scale '" + std::string(fields[k]) + "' is not a number");
    if (!std::isfinite(h->scale[k]) || std::abs(h->scale[k]) > kMaxScale)
      in.Fail("scale '" + std::string(fields[k]) + "' is not finite or beyond +-1e6");
  }
  const std::vector<int64_t> bias = ReadIntLine(in, 6, -kMaxBias, kMaxBias, "the biases");
  for (int k = 0; k < 6; ++k) h->bias[k] = bias[k];
}

Model EmptyModel(const PtmHeader& h) {
  Model m;
  m.width = h.width;
  m.height = h.height;
  m.basis = Basis::kPtm;
  m.value_max = 255.0;
  const bool lrgb = h.variant == PtmVariant::kLrgb || h.variant == PtmVariant::kJpegLrgb;
  m.factoring = lrgb ? Factoring::kMalzbender : Factoring::kRgb;
  m.channels = h.variant == PtmVariant::kLum ? 1 : 3;
  return m;
}

// Fills the model from `get(plane, file_pixel)` (file row 0 = bottom row). Planes: RGB
// c * 6 + k; LRGB a0..a5 then R, G, B; LUM a0..a5.
//
// Coefficients are kept as (byte - bias) * scale, not truncated to integers as RTIViewer does:
// for tablet1.ptm (scale 2, integer biases) every product is already an integer, so truncation
// cannot change its render, which matches RTIViewer's reference without it (real_files_test).
// Files with fractional scales (ours included) keep their precision rather than losing up to
// one output level per coefficient, as they do in RTIViewer.
template <typename Get>
void FillModel(const PtmHeader& h, const Get& get, Model* m) {
  m->Allocate();
  const int planes = m->CoeffPlanes();
  const bool lrgb = m->factoring != Factoring::kRgb;
  for (int file_row = 0; file_row < h.height; ++file_row) {
    const int row = h.height - 1 - file_row;
    for (int col = 0; col < h.width; ++col) {
      const size_t fi = static_cast<size_t>(file_row) * h.width + col;
      const size_t mi = static_cast<size_t>(row) * h.width + col;
      float* a = m->coeffs.data() + mi * m->FloatsPerPixel();
      for (int p = 0; p < planes * 6; ++p) {
        const int k = p % 6;
        a[p] =
            static_cast<float>((static_cast<double>(get(p, fi)) - h.bias[k]) * h.scale[k] / 255.0);
      }
      if (lrgb) {
        for (int c = 0; c < 3; ++c)
          m->chroma[mi * 3 + c] = static_cast<float>(get(6 + c, fi) / 255.0);
      }
    }
  }
}

void ReadUncompressed(ByteReader& in, const PtmHeader& h, Model* m) {
  const size_t planes = static_cast<size_t>(h.Planes());
  if (h.Pixels() > in.Remaining() / planes)
    in.Fail("truncated: " + std::to_string(h.width) + "x" + std::to_string(h.height) + " " +
            h.format_name + " needs " + std::to_string(planes) + " bytes per pixel, only " +
            std::to_string(in.Remaining()) + " bytes follow the header");
  const std::vector<uint8_t> b = in.Bytes(h.Pixels() * planes, "the coefficient data");
  const size_t n = h.Pixels();
  // PTM_1.1 LRGB: a0..a5, R, G, B per pixel. PTM_1.2 LRGB: a block of a0..a5, then R, G, B.
  const auto interleaved = [&](int p, size_t i) { return b[i * 9 + p]; };
  const auto lrgb = [&](int p, size_t i) {
    return p < 6 ? b[i * 6 + p] : b[n * 6 + i * 3 + p - 6];
  };
  // RGB: one block of a0..a5 per channel; LUM: the first block only.
  const auto blocks = [&](int p, size_t i) { return b[(p / 6) * n * 6 + i * 6 + p % 6]; };
  if (h.variant == PtmVariant::kLrgb && h.version == "PTM_1.1") {
    FillModel(h, interleaved, m);
  } else if (h.variant == PtmVariant::kLrgb) {
    FillModel(h, lrgb, m);
  } else {
    FillModel(h, blocks, m);
  }
}

}  // namespace

PtmHeader ReadPtmHeader(ByteReader& in) {
  PtmHeader h;
  h.version = in.Line("the version line");
  if (h.version != "PTM_1.1" && h.version != "PTM_1.2")
    in.Fail("not a PTM file (the first line is not PTM_1.1 or PTM_1.2)");
  h.format_name = in.Line("the format line");
  h.variant = ParseVariant(in, h.format_name);
  ReadSize(in, &h);
  ReadScalesAndBiases(in, &h);
  return h;
}

std::ifstream OpenModelFile(const std::filesystem::path& path, size_t* size) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string(), "no such file");
  *size = static_cast<size_t>(std::filesystem::file_size(path, ec));
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) throw InputError(path.string(), "cannot open for reading");
  return in;
}

}  // namespace internal

Model ReadPtm(std::istream& stream, const std::string& source, size_t size_limit) {
  using namespace internal;
  ByteReader in(stream, source, size_limit);
  const PtmHeader h = ReadPtmHeader(in);
  Model m = EmptyModel(h);
  if (h.Jpeg()) {
    const std::vector<JpegPlaneInfo> info = ReadJpegHeader(in, h);
    const std::vector<std::vector<int32_t>> planes = ReadJpegPlanes(in, h, info);
    const auto get = [&](int p, size_t i) { return planes[p][i]; };
    FillModel(h, get, &m);
  } else {
    ReadUncompressed(in, h, &m);
  }
  m.Validate(source);
  return m;
}

Model ReadPtm(const std::filesystem::path& path) {
  size_t size = 0;
  std::ifstream in = internal::OpenModelFile(path, &size);
  return ReadPtm(in, path.string(), size);
}

namespace {
// The header of the .ptm at `path`, checked against the file's size (for JPEG planes, their
// table): a size the file cannot hold is bad input before anything is allocated.
internal::PtmHeader ReadCheckedPtmHeader(const std::filesystem::path& path) {
  using namespace internal;
  size_t size = 0;
  std::ifstream stream = OpenModelFile(path, &size);
  ByteReader in(stream, path.string(), size);
  const PtmHeader h = ReadPtmHeader(in);
  if (h.Jpeg()) {
    ReadJpegHeader(in, h);  // Validates the plane table and its sizes against the file.
  } else if (h.Pixels() > in.Remaining() / h.Planes()) {
    in.Fail("truncated: the header claims more pixels than the file holds");
  }
  return h;
}
}  // namespace

std::string DescribePtm(const std::filesystem::path& path) {
  const internal::PtmHeader h = ReadCheckedPtmHeader(path);
  return h.version + " " + h.format_name + " " + std::to_string(h.width) + "x" +
         std::to_string(h.height);
}

Model ReadPtmShape(const std::filesystem::path& path) { return internal::EmptyModel(ReadCheckedPtmHeader(path)); }

}  // namespace ptm
