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

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "model/ptm_format.h"
#include "model/ptm_quantise.h"

namespace ptm {
namespace {
using namespace internal;

void CheckWritable(const Model& m, PtmFormat format, const std::string& target) {
  m.Validate(target);
  CheckPtmShape(m, format, target);
}

float LrgbScale(const Model& m, PtmFormat format, size_t i) {
  return format == PtmFormat::kLrgb ? LrgbChromaScale(m.chroma.data() + i * 3) : 1.0f;
}

// Coefficient j (plane j / 6, term j % 6) of pixel i in output units, as written: every pass
// computes it by this one expression, so the range pass and the quantiser agree to the bit.
inline float OutputValue(const float* a, float s, int j) { return 255.0f * s * a[j]; }

// Range of each coefficient k (output units) over all pixels and planes, widened to include 0,
// in one parallel pass; N = FloatsPerPixel() (18 for RGB, 6 for LRGB) is a template argument so
// the per-pixel run of N values vectorises.
template <int N>
std::array<Range, 6> PlaneRangesOf(const Model& m, PtmFormat format, bool* finite) {
  std::array<Range, 6> total;
  std::mutex mutex;
  cv::parallel_for_(cv::Range(0, m.height), [&](const cv::Range& rows) {
    float lo[N] = {}, hi[N] = {};
    bool part_finite = true;
    for (int row = rows.start; row < rows.end; ++row)
      for (int x = 0; x < m.width; ++x) {
        const size_t i = static_cast<size_t>(row) * m.width + x;
        const float s = LrgbScale(m, format, i);
        const float* a = m.coeffs.data() + i * N;
        bool ok = std::isfinite(s);
        for (int j = 0; j < N; ++j) {
          const float v = OutputValue(a, s, j);
          ok &= std::abs(v) <= std::numeric_limits<float>::max();  // False for NaN and Inf.
          lo[j] = std::min(lo[j], v);
          hi[j] = std::max(hi[j], v);
        }
        part_finite &= ok;
      }
    std::lock_guard lock(mutex);
    *finite = *finite && part_finite;
    for (int j = 0; j < N; ++j) {
      total[j % 6].lo = std::min(total[j % 6].lo, lo[j]);
      total[j % 6].hi = std::max(total[j % 6].hi, hi[j]);
    }
  });
  return total;
}

// Throws InputError naming `target` when a coefficient (or an LRGB chroma) is not finite.
std::array<Range, 6> PlaneRanges(const Model& m, PtmFormat format, const std::string& target) {
  bool finite = true;
  const std::array<Range, 6> range =
      m.FloatsPerPixel() == 18 ? PlaneRangesOf<18>(m, format, &finite) : PlaneRangesOf<6>(m, format, &finite);
  if (!finite) throw InputError(target, "the model has non-finite coefficients");
  return range;
}

void WritePtmTo(std::ostream& out, const Model& m, PtmFormat format, const std::string& target) {
  CheckWritable(m, format, target);
  const int planes = m.CoeffPlanes();  // 3 for RGB, 1 (luminance) for LRGB.
  const int n = static_cast<int>(m.FloatsPerPixel());
  const std::array<Range, 6> range = PlaneRanges(m, format, target);
  const std::array<Quantiser, 6> q = ChooseQuantisers(range, target);
  const RowQuantiser quantise(q, range);
  const std::string header = PtmHeaderText(m.width, m.height, format, q);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  // Plane by plane, in bands of file rows (bottom to top), so no copy of the whole block is held.
  constexpr int kBandRows = 64;
  const size_t row_values = static_cast<size_t>(m.width) * 6;
  std::vector<uint8_t> band(kBandRows * row_values);
  for (int c = 0; c < planes; ++c) {
    for (int fr0 = 0; fr0 < m.height; fr0 += kBandRows) {
      const int rows = std::min(kBandRows, m.height - fr0);
      cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range_rows) {
        std::vector<float> values(row_values);
        for (int j = range_rows.start; j < range_rows.end; ++j) {
          const size_t row = static_cast<size_t>(m.height - 1 - (fr0 + j));  // Model row, top first.
          for (int x = 0; x < m.width; ++x) {
            const size_t i = row * m.width + x;
            const float s = LrgbScale(m, format, i);
            const float* a = m.coeffs.data() + i * n;
            for (int k = 0; k < 6; ++k) values[static_cast<size_t>(x) * 6 + k] = OutputValue(a, s, c * 6 + k);
          }
          quantise.Quantise(values.data(), row_values, band.data() + j * row_values);
        }
      });
      out.write(reinterpret_cast<const char*>(band.data()), static_cast<std::streamsize>(rows * row_values));
    }
  }
  if (format == PtmFormat::kLrgb) {
    std::vector<uint8_t> rgb(static_cast<size_t>(m.width) * 3);
    for (int fr = 0; fr < m.height; ++fr) {
      const size_t row = static_cast<size_t>(m.height - 1 - fr);
      for (int x = 0; x < m.width; ++x) {
        const size_t i = row * m.width + x;
        const double s = LrgbScale(m, format, i);
        for (int c = 0; c < 3; ++c) {
          if (!std::isfinite(m.chroma[i * 3 + c])) throw InputError(target, "the model has non-finite chroma");
          rgb[static_cast<size_t>(x) * 3 + c] = ToByte(255.0 * m.chroma[i * 3 + c] / s);
        }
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
