// CHI .rti files with the HSH basis (formats.md): '#' comment lines, then the type (3), the
// width, height and colours, the terms, basis type and bytes per element; then float32
// little-endian scales and biases, then per pixel `terms` R, G and B bytes, rows top first.
#include "model/rti_format.h"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>
#include <ostream>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/ptm_jpeg.h"

namespace ptm {
namespace {

using internal::ByteReader;

constexpr int kRtiTypeHsh = 3;
constexpr int kWrittenBasisType = 2;  // What the HSH files we know (vase.rti) carry.

struct RtiHeader {
  int width = 0;
  int height = 0;
  int terms = 0;
  size_t Pixels() const { return static_cast<size_t>(width) * height; }
  size_t DataBytes() const { return Pixels() * 3 * terms; }
};

// The next header line that is not a '#' comment, parsed as `count` integers.
std::vector<int64_t> ReadDataLine(ByteReader& in, size_t count, int64_t lo, int64_t hi,
                                  const std::string& what) {
  std::string line = in.Line(what);
  while (!line.empty() && line[0] == '#') line = in.Line(what);
  return internal::ParseIntLine(in, line, count, lo, hi, what);
}

Basis BasisForTerms(int terms) {
  return terms == 4 ? Basis::kHsh4 : terms == 9 ? Basis::kHsh9 : Basis::kHsh16;
}

RtiHeader ReadRtiHeader(ByteReader& in) {
  constexpr int64_t kIntMax = std::numeric_limits<int>::max();
  constexpr int64_t kIntMin = std::numeric_limits<int>::min();
  const int64_t type = ReadDataLine(in, 1, kIntMin, kIntMax, "the RTI type line")[0];
  if (type != kRtiTypeHsh)
    in.Fail("RTI type " + std::to_string(type) + " is not supported (only HSH, type 3)");
  const auto size = ReadDataLine(in, 3, 1, kIntMax, "the width, height and colours line");
  if (size[2] != 3) in.Fail(std::to_string(size[2]) + " colours: only 3 (RGB) are supported");
  const auto basis = ReadDataLine(in, 3, 0, kIntMax, "the terms, basis type and element size line");
  if (basis[0] != 4 && basis[0] != 9 && basis[0] != 16)
    in.Fail(std::to_string(basis[0]) + " HSH terms: only 4, 9 and 16 are supported");
  if (basis[2] != 1) in.Fail(std::to_string(basis[2]) + " bytes per element: only 1 is supported");
  RtiHeader h;
  h.width = static_cast<int>(size[0]);
  h.height = static_cast<int>(size[1]);
  h.terms = static_cast<int>(basis[0]);
  // Checked before anything is allocated; terms * 3 <= 48, so the product cannot overflow.
  const size_t needed_per_pixel = 3 * static_cast<size_t>(h.terms);
  const size_t floats = 8 * static_cast<size_t>(h.terms);
  if (in.Remaining() < floats || h.Pixels() > (in.Remaining() - floats) / needed_per_pixel)
    in.Fail("truncated: " + std::to_string(h.width) + "x" + std::to_string(h.height) + " with " +
            std::to_string(h.terms) + " terms needs more than the " +
            std::to_string(in.Remaining()) + " bytes after the header");
  return h;
}

// The model an .rti of header `h` holds, without its coefficients.
Model ShapeOf(const RtiHeader& h) {
  Model m;
  m.width = h.width;
  m.height = h.height;
  m.basis = BasisForTerms(h.terms);
  m.factoring = Factoring::kRgb;
  m.channels = 3;
  m.value_max = 255.0;
  return m;
}

void ReadFloats(ByteReader& in, int count, const std::string& what, float* out) {
  uint8_t bytes[4 * 16];
  in.Read(bytes, 4 * static_cast<size_t>(count), what);
  for (int i = 0; i < count; ++i) {
    const uint8_t* b = bytes + 4 * i;
    const uint32_t bits =
        uint32_t{b[0]} | (uint32_t{b[1]} << 8) | (uint32_t{b[2]} << 16) | (uint32_t{b[3]} << 24);
    out[i] = std::bit_cast<float>(bits);
    if (!std::isfinite(out[i])) in.Fail(what + " " + std::to_string(i) + " is not finite");
  }
}

void AppendFloat(float v, std::string* out) {
  const uint32_t bits = std::bit_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((bits >> (8 * i)) & 0xFF));
}

// value = (byte / 255) * scale + bias, in double, stored as float: the same expression the
// writer inverts, so a model read back from our own file writes the same bytes again.
float Dequantise(uint8_t byte, float scale, float bias) {
  return static_cast<float>(byte / 255.0 * static_cast<double>(scale) + static_cast<double>(bias));
}

// The smallest float scale for which the top byte (255) reads back at least `hi`: with bias `lo`
// the reader's range then starts exactly at lo and ends at or just above hi, and choosing again
// from that range gives the same scale and bias.
float MinimalScale(float lo, float hi) {
  const auto top = [lo](float s) { return Dequantise(255, s, lo); };
  float s = static_cast<float>(static_cast<double>(hi) - static_cast<double>(lo));
  constexpr float kInf = std::numeric_limits<float>::infinity();
  while (std::isfinite(s) && top(s) < hi) s = std::nextafter(s, kInf);
  while (s > 0 && top(std::nextafter(s, 0.0f)) >= hi) s = std::nextafter(s, 0.0f);
  return s;
}

void CheckWritable(const Model& m, const std::string& target) {
  m.Validate(target);
  internal::CheckRtiShape(m, target);
  if (!std::all_of(m.coeffs.begin(), m.coeffs.end(), [](float v) { return std::isfinite(v); }))
    throw InputError(target, "the model has non-finite coefficients");
}

void WriteRtiTo(std::ostream& out, const Model& m, const std::string& target) {
  CheckWritable(m, target);
  const int terms = m.Terms();
  // Each term's range, rows in parallel; then the bytes a band of rows at a time, quantised in
  // parallel into one reused buffer (a 2048x2048 HSH-16 file is 201 MB: no copy of it held).
  const size_t row_values = static_cast<size_t>(m.width) * m.CoeffPlanes() * terms;
  internal::RtiRanges ranges(terms);
  std::mutex mutex;
  cv::parallel_for_(cv::Range(0, m.height), [&](const cv::Range& rows) {
    internal::RtiRanges part(terms);
    for (int r = rows.start; r < rows.end; ++r)
      part.Add(m.coeffs.data() + static_cast<size_t>(r) * row_values, row_values);
    std::lock_guard lock(mutex);
    ranges.Merge(part);
  });
  const std::vector<float> scale = internal::RtiScales(ranges, target);
  const std::string header = internal::RtiHeaderText(m.width, m.height, scale, ranges.lo);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  constexpr int kBandRows = 32;
  std::vector<uint8_t> bytes(static_cast<size_t>(kBandRows) * row_values);  // As the model: pixel, colour, term.
  for (int r0 = 0; r0 < m.height && out; r0 += kBandRows) {
    const int rows = std::min(kBandRows, m.height - r0);
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
      for (int r = band.start; r < band.end; ++r)
        internal::QuantiseRti(m.coeffs.data() + static_cast<size_t>(r0 + r) * row_values, row_values, scale,
                              ranges.lo, bytes.data() + static_cast<size_t>(r) * row_values);
    });
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(rows * row_values));
  }
  if (!out) throw InputError(target, "write failed");
}

}  // namespace

namespace internal {

void CheckRtiShape(const Model& m, const std::string& target) {
  if (m.basis == Basis::kPtm)
    throw InputError(target,
                     "an .rti holds an HSH basis (hsh4, hsh9, hsh16), this model uses "
                     "ptm (write it as .ptm or .exr instead)");
  if (m.factoring != Factoring::kRgb || m.channels != 3)
    throw InputError(target, "an .rti needs the rgb factoring with 3 channels, this model uses " +
                                 FactoringName(m.factoring) + " with " +
                                 std::to_string(m.channels) + " channel(s)");
  if (m.linear_light)
    throw InputError(target,
                     "RTI viewers show coefficients as display (sRGB) values, this model "
                     "is in linear light (fit it without linear light for an .rti)");
}

RtiRanges::RtiRanges(int terms)
    : lo(terms, std::numeric_limits<float>::max()), hi(terms, std::numeric_limits<float>::lowest()) {}

void RtiRanges::Add(const float* a, size_t values) {
  const size_t terms = lo.size();
  for (size_t j = 0; j < values; j += terms)
    for (size_t k = 0; k < terms; ++k) {
      lo[k] = std::min(lo[k], a[j + k]);
      hi[k] = std::max(hi[k], a[j + k]);
    }
}

void RtiRanges::Merge(const RtiRanges& other) {
  for (size_t k = 0; k < lo.size(); ++k) lo[k] = std::min(lo[k], other.lo[k]), hi[k] = std::max(hi[k], other.hi[k]);
}

std::vector<float> RtiScales(const RtiRanges& ranges, const std::string& target) {
  std::vector<float> scale(ranges.lo.size());
  for (size_t k = 0; k < scale.size(); ++k) {
    scale[k] = MinimalScale(ranges.lo[k], ranges.hi[k]);
    if (!std::isfinite(scale[k]))
      throw InputError(target, "term " + std::to_string(k) + " spans more than a float holds");
  }
  return scale;
}

std::string RtiHeaderText(int width, int height, const std::vector<float>& scale, const std::vector<float>& bias) {
  const int terms = static_cast<int>(scale.size());
  std::string header = "#HSH1.2\r\n" + std::to_string(kRtiTypeHsh) + "\r\n" + std::to_string(width) + " " +
                       std::to_string(height) + " 3\r\n" + std::to_string(terms) + " " +
                       std::to_string(kWrittenBasisType) + " 1\r\n";
  for (int k = 0; k < terms; ++k) AppendFloat(scale[k], &header);
  for (int k = 0; k < terms; ++k) AppendFloat(bias[k], &header);
  return header;
}

void QuantiseRti(const float* a, size_t values, const std::vector<float>& scale, const std::vector<float>& bias,
                 uint8_t* out) {
  // Each value exactly as the writer always computed it: x = (a - bias) / scale * 255 in double,
  // std::lround (half away from zero), clamped to 0..255; a constant term (scale 0) is byte 0.
  // In blocks of 4 pixels (a multiple of the terms and of the 4-double vector) against each
  // term's bias, scale and mask repeated 4 times.
  constexpr size_t kRepeat = 4;
  const size_t terms = scale.size(), block = terms * kRepeat;
  alignas(32) double lo[kRepeat * kMaxTerms], step[kRepeat * kMaxTerms], keep[kRepeat * kMaxTerms];
  for (size_t i = 0; i < block; ++i) {
    const size_t k = i % terms;
    lo[i] = bias[k];
    step[i] = scale[k] == 0 ? 1.0 : scale[k];
    keep[i] = scale[k] == 0 ? 0.0 : 1.0;
  }
  // r = trunc(x) and the fraction x - r are exact, so r + (|x - r| >= 0.5 ? sign(x) : 0) is
  // lround(x) for every finite x.
  const auto one = [&](float v, size_t t) {
    const double x = (static_cast<double>(v) - lo[t]) / step[t] * 255.0;
    double r = std::trunc(x);
    r += std::abs(x - r) >= 0.5 ? std::copysign(1.0, x) : 0.0;
    return static_cast<uint8_t>(static_cast<int>(std::min(std::max(r, 0.0), 255.0) * keep[t]));
  };
  size_t i = 0;
#if defined(__AVX2__)
  const __m256d half = _mm256_set1_pd(0.5), sign = _mm256_set1_pd(-0.0), unit = _mm256_set1_pd(1.0);
  const __m256d zero = _mm256_setzero_pd(), top = _mm256_set1_pd(255.0);
  for (; i + block <= values; i += block)
    for (size_t t = 0; t < block; t += 4) {
      const __m256d v = _mm256_cvtps_pd(_mm_loadu_ps(a + i + t));
      const __m256d x = _mm256_mul_pd(_mm256_div_pd(_mm256_sub_pd(v, _mm256_load_pd(lo + t)), _mm256_load_pd(step + t)),
                                      top);
      __m256d r = _mm256_round_pd(x, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
      const __m256d frac = _mm256_andnot_pd(sign, _mm256_sub_pd(x, r));
      const __m256d away = _mm256_or_pd(_mm256_and_pd(sign, x), unit);  // copysign(1, x)
      r = _mm256_add_pd(r, _mm256_and_pd(_mm256_cmp_pd(frac, half, _CMP_GE_OQ), away));
      r = _mm256_mul_pd(_mm256_min_pd(_mm256_max_pd(r, zero), top), _mm256_load_pd(keep + t));
      alignas(16) int32_t q[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(q), _mm256_cvttpd_epi32(r));
      for (int j = 0; j < 4; ++j) out[i + t + j] = static_cast<uint8_t>(q[j]);
    }
#endif
  for (; i < values; ++i) out[i] = one(a[i], i % block);
}

}  // namespace internal

Model ReadRti(std::istream& stream, const std::string& source, size_t size_limit) {
  ByteReader in(stream, source, size_limit);
  const RtiHeader h = ReadRtiHeader(in);
  float scale[kMaxTerms], bias[kMaxTerms];
  ReadFloats(in, h.terms, "scale", scale);
  ReadFloats(in, h.terms, "bias", bias);
  // Finite scale and bias can still dequantise beyond float range (3e38 * 1 + 3e38); the value
  // is monotonic in the byte, so bytes 0 and 255 bound every coefficient of the term.
  for (int k = 0; k < h.terms; ++k)
    if (!std::isfinite(Dequantise(0, scale[k], bias[k])) ||
        !std::isfinite(Dequantise(255, scale[k], bias[k])))
      in.Fail("term " + std::to_string(k) + ": scale and bias give values beyond float range");
  const std::vector<uint8_t> bytes = in.Bytes(h.DataBytes(), "the coefficient data");
  Model m = ShapeOf(h);
  m.Allocate();  // Same layout as the file: rows top first, pixel, colour, term.
  for (size_t i = 0; i < bytes.size(); ++i) {
    const int k = static_cast<int>(i % h.terms);
    m.coeffs[i] = Dequantise(bytes[i], scale[k], bias[k]);
  }
  m.Validate(source);
  return m;
}

Model ReadRti(const std::filesystem::path& path) {
  size_t size = 0;
  std::ifstream in = internal::OpenModelFile(path, &size);
  return ReadRti(in, path.string(), size);
}

void WriteRti(std::ostream& out, const Model& model) { WriteRtiTo(out, model, "RTI output"); }

void WriteRti(const std::filesystem::path& path, const Model& model) {
  CheckWritable(model, path.string());  // Before a temporary file exists.
  WriteStreamAtomic(path, [&](std::ostream& out) { WriteRtiTo(out, model, path.string()); });
}

Model ReadRtiShape(const std::filesystem::path& path) {
  size_t size = 0;
  std::ifstream stream = internal::OpenModelFile(path, &size);
  ByteReader in(stream, path.string(), size);
  return ShapeOf(ReadRtiHeader(in));
}

std::string DescribeRti(const std::filesystem::path& path) {
  size_t size = 0;
  std::ifstream stream = internal::OpenModelFile(path, &size);
  ByteReader in(stream, path.string(), size);
  const RtiHeader h = ReadRtiHeader(in);
  return "RTI HSH " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", " +
         std::to_string(h.terms) + " terms, 3 colours, 1 byte per term";
}

}  // namespace ptm
