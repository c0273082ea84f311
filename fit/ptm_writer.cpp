// Writing PTM_1.2 PTM_FORMAT_RGB and PTM_FORMAT_LRGB exactly as RTIViewer needs them
// (formats.md): LF line endings, width and height on their own lines, six floats then six
// integer biases, rows bottom to top, coefficients in 0..255 output units.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>
#include <ostream>

#include "capture/atomic_file.h"
#include "capture/error.h"
#include "fit/ptm_format.h"
#include "fit/ptm_jpeg.h"

namespace ptm {
namespace {

// A written scale has 6 significant digits: float coefficients read back from a file carry a
// relative error up to 2^-24 (6e-8), 0.06 of a sixth digit, which the tolerances below absorb so
// the choice of scale is the same for a model read back from our own file.
constexpr int kScaleDigits = 6;
constexpr double kDigitTolerance = 0.25;  // Of a last digit: above float noise, below a digit.
constexpr double kCoverSlack = 5e-6;      // Relative: what kDigitTolerance can take off a scale.
constexpr double kMaxScale = 1e6;         // The reader's bound (ptm_reader.cpp).

// One coefficient's quantiser: a = (byte - bias) * scale, byte 0..255, a in output units.
struct Quantiser {
  std::string scale_text;  // As written; `scale` is parsed back from it, as a reader would.
  double scale = 1.0;
  int bias = 0;
};

int Decimals(double x) {
  const int magnitude = static_cast<int>(std::floor(std::log10(x) + 1e-6));
  return std::clamp(kScaleDigits - 1 - magnitude, 0, 20);
}

// x rounded up to `decimals` places, up to kDigitTolerance: a scale read back from a file,
// already on the grid but for float noise, stays where it is.
double CeilAt(double x, int decimals) {
  const double p = std::pow(10.0, decimals);
  return std::ceil(x * p - kDigitTolerance) / p;
}

std::string FixedText(double x, int decimals) {
  char buffer[64];
  auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, x, std::chars_format::fixed, decimals);
  return ec == std::errc() ? std::string(buffer, end) : std::string("1.00000");
}

// The smallest written scale for which some integer bias 0..255 maps the range [lo, hi]
// (lo <= 0 <= hi) into bytes 0..255, and the smallest such bias. Widening the plane's range to
// include zero keeps the bias a byte, as in tablet1.ptm and the spec's example header.
//
// Chosen this way the map is a fixed point: once the extreme values take the end bytes
// (WritePtmTo), a model read back from the file spans exactly bytes 0 (or the bias) to 255 (or
// the bias) of the same quantiser, so writing it again gives the same file.
Quantiser ChooseQuantiser(double lo, double hi) {
  Quantiser q;
  if (lo == 0 && hi == 0) {
    q.scale_text = "1.00000";
    return q;
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double best = kInf;
  for (int b = 0; b <= 255; ++b) {
    const double below = b == 0 ? (lo < 0 ? kInf : 0.0) : -lo / b;
    const double above = b == 255 ? (hi > 0 ? kInf : 0.0) : hi / (255 - b);
    best = std::min(best, std::max(below, above));
  }
  int decimals = Decimals(best);
  double scale = CeilAt(best, decimals);
  if (Decimals(scale) != decimals) {  // Rounded up to a power of ten: one digit fewer.
    decimals = Decimals(scale);
    scale = CeilAt(best, decimals);
  }
  q.scale_text = FixedText(scale, decimals);
  internal::ParseDouble(q.scale_text, &q.scale);
  for (int b = 0; b <= 255; ++b) {
    if (b * q.scale >= -lo * (1 - kCoverSlack) && (255 - b) * q.scale >= hi * (1 - kCoverSlack)) {
      q.bias = b;
      break;
    }
  }
  return q;
}

uint8_t ToByte(double x) { return static_cast<uint8_t>(std::clamp<long>(std::lround(x), 0, 255)); }

void CheckWritable(const Model& m, PtmFormat format, const std::string& target) {
  m.Validate(target);
  if (m.basis != Basis::kPtm)
    throw InputError(target, "a .ptm holds the PTM basis only, this model uses " +
                                 BasisName(m.basis) + " (write it as .rti or .exr instead)");
  if (format == PtmFormat::kLrgb && m.factoring != Factoring::kMalzbender &&
      m.factoring != Factoring::kLength)
    throw InputError(target,
                     "PTM_FORMAT_LRGB needs the malzbender or length factoring "
                     "(colour = chroma * L), this model uses " +
                         FactoringName(m.factoring) + (m.channels == 1 ? " (grey)" : ""));
  if (format == PtmFormat::kRgb && (m.factoring != Factoring::kRgb || m.channels != 3))
    throw InputError(target,
                     "PTM_FORMAT_RGB needs the rgb factoring with 3 channels, this model "
                     "uses " +
                         FactoringName(m.factoring) + " with " + std::to_string(m.channels) +
                         " channel(s)");
  if (m.linear_light)
    throw InputError(target,
                     "PTM viewers show coefficients as display (sRGB) values, this model "
                     "is in linear light (fit it without linear light for a .ptm)");
  const auto finite = [](float v) { return std::isfinite(v); };
  if (!std::all_of(m.coeffs.begin(), m.coeffs.end(), finite) ||
      !std::all_of(m.chroma.begin(), m.chroma.end(), finite))
    throw InputError(target, "the model has non-finite coefficients");
}

// Coefficient k of plane c of the pixel at file position fi (rows bottom to top) lands at
// byte c * pixels * 6 + fi * 6 + k of the coefficient block.

// LRGB stores chroma as bytes, so chroma above 1 (a saturated colour under the malzbender
// factoring, whose chroma is C / mean(C)) would clip. The product chroma * L is what is
// rendered, so each pixel's chroma is scaled to a maximum of 1 and its luminance
// coefficients by the same factor: exact, and it uses the whole byte range for chroma.
float LrgbScale(const Model& m, PtmFormat format, size_t i) {
  if (format != PtmFormat::kLrgb) return 1.0f;
  const float* c = m.chroma.data() + i * 3;
  const float top = std::max({c[0], c[1], c[2]});
  return top > 1e-6f ? top : 1.0f;
}

struct Extremes {
  double lo = 0, hi = 0;        // Range of the values, widened to include 0.
  size_t lo_at = 0, hi_at = 0;  // Block index of the smallest and largest value.
  size_t lo_key = SIZE_MAX, hi_key = SIZE_MAX;  // Their order (pixel, plane): first one wins ties.

  void Add(double a, size_t key, size_t at) {
    if (a < lo || (a == lo && a < 0 && key < lo_key)) lo = a, lo_at = at, lo_key = key;
    if (a > hi || (a == hi && a > 0 && key < hi_key)) hi = a, hi_at = at, hi_key = key;
  }
  void Merge(const Extremes& o) {
    if (o.lo < 0) Add(o.lo, o.lo_key, o.lo_at);
    if (o.hi > 0) Add(o.hi, o.hi_key, o.hi_at);
  }
};

// Range of each coefficient k (output units) over all pixels and planes, in one parallel pass.
std::array<Extremes, 6> PlaneRanges(const Model& m, PtmFormat format) {
  std::array<Extremes, 6> total;
  std::mutex mutex;
  const int planes = m.CoeffPlanes();
  cv::parallel_for_(cv::Range(0, m.height), [&](const cv::Range& rows) {
    std::array<Extremes, 6> part;
    for (int row = rows.start; row < rows.end; ++row) {
      const size_t file_row = static_cast<size_t>(m.height - 1 - row);  // Rows bottom to top.
      for (int x = 0; x < m.width; ++x) {
        const size_t i = static_cast<size_t>(row) * m.width + x, fi = file_row * m.width + x;
        const double s = LrgbScale(m, format, i);
        const float* a = m.coeffs.data() + i * m.FloatsPerPixel();
        for (int c = 0; c < planes; ++c)
          for (int k = 0; k < 6; ++k) part[k].Add(255.0 * s * a[c * 6 + k], i * planes + c, c * m.Pixels() * 6 + fi * 6 + k);
      }
    }
    std::lock_guard lock(mutex);
    for (int k = 0; k < 6; ++k) total[k].Merge(part[k]);
  });
  return total;
}

std::string Header(const Model& m, PtmFormat format, const std::array<Quantiser, 6>& q) {
  std::string h = "PTM_1.2\n";
  h += format == PtmFormat::kLrgb ? "PTM_FORMAT_LRGB\n" : "PTM_FORMAT_RGB\n";
  h += std::to_string(m.width) + "\n" + std::to_string(m.height) + "\n";
  for (int k = 0; k < 6; ++k) h += q[k].scale_text + (k < 5 ? " " : "\n");
  for (int k = 0; k < 6; ++k) h += std::to_string(q[k].bias) + (k < 5 ? " " : "\n");
  return h;
}

void WritePtmTo(std::ostream& out, const Model& m, PtmFormat format, const std::string& target) {
  CheckWritable(m, format, target);
  const int planes = m.CoeffPlanes();  // 3 for RGB, 1 (luminance) for LRGB.
  std::array<Quantiser, 6> q;
  const std::array<Extremes, 6> range = PlaneRanges(m, format);
  for (int k = 0; k < 6; ++k) {
    q[k] = ChooseQuantiser(range[k].lo, range[k].hi);
    if (!(q[k].scale <= kMaxScale))
      throw InputError(target, "coefficient " + std::to_string(k) + " spans more than a PTM holds");
  }
  const std::string header = Header(m, format, q);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  // Written in bands of file rows (bottom to top), so no copy of the whole block is held. The
  // plane's extreme values take the end bytes, less than 1.004 steps from their exact positions
  // (ChooseQuantiser's bias and scale leave under one step of slack at either end), so the range
  // of the file's own values is the quantiser's.
  constexpr int kBandRows = 64;
  std::vector<uint8_t> band(static_cast<size_t>(kBandRows) * m.width * 6);
  for (int c = 0; c < planes; ++c) {
    for (int fr0 = 0; fr0 < m.height; fr0 += kBandRows) {
      const int rows = std::min(kBandRows, m.height - fr0);
      cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range_rows) {
        for (int j = range_rows.start; j < range_rows.end; ++j) {
          const size_t row = static_cast<size_t>(m.height - 1 - (fr0 + j));  // Model row, top first.
          for (int x = 0; x < m.width; ++x) {
            const size_t i = row * m.width + x;
            const double s = LrgbScale(m, format, i);
            uint8_t* dst = band.data() + (static_cast<size_t>(j) * m.width + x) * 6;
            const size_t fi = static_cast<size_t>(fr0 + j) * m.width + x;
            for (int k = 0; k < 6; ++k) {
              const size_t at = c * m.Pixels() * 6 + fi * 6 + k;
              const double a = 255.0 * s * m.coeffs[i * m.FloatsPerPixel() + c * 6 + k];
              dst[k] = ToByte(a / q[k].scale + q[k].bias);
              if (range[k].lo < 0 && at == range[k].lo_at) dst[k] = 0;
              if (range[k].hi > 0 && at == range[k].hi_at) dst[k] = 255;
            }
          }
        }
      });
      out.write(reinterpret_cast<const char*>(band.data()), static_cast<std::streamsize>(rows) * m.width * 6);
    }
  }
  if (format == PtmFormat::kLrgb) {
    std::vector<uint8_t> rgb(static_cast<size_t>(m.width) * 3);
    for (int fr = 0; fr < m.height; ++fr) {
      const size_t row = static_cast<size_t>(m.height - 1 - fr);
      for (int x = 0; x < m.width; ++x) {
        const size_t i = row * m.width + x;
        const double s = LrgbScale(m, format, i);
        for (int c = 0; c < 3; ++c) rgb[static_cast<size_t>(x) * 3 + c] = ToByte(255.0 * m.chroma[i * 3 + c] / s);
      }
      out.write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
    }
  }
  if (!out) throw InputError(target, "write failed");
}

}  // namespace

void WritePtm(std::ostream& out, const Model& model, PtmFormat format) {
  WritePtmTo(out, model, format, "PTM output");
}

void WritePtm(const std::filesystem::path& path, const Model& model, PtmFormat format) {
  CheckWritable(model, format, path.string());  // Before a temporary file exists.
  WriteStreamAtomic(path,
                    [&](std::ostream& out) { WritePtmTo(out, model, format, path.string()); });
}

}  // namespace ptm
