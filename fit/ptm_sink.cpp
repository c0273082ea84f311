#include "fit/ptm_sink.h"

#include <immintrin.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "capture/atomic_file.h"
#include "capture/error.h"

namespace ptm {
namespace {
using namespace internal;

constexpr float kHalfMax = 65504.0f;

// Float to half and back, round to nearest even, eight at a time with F16C.
#if defined(__F16C__)
void ToHalves(const float* in, size_t n, uint16_t* out) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; ++i) out[i] = _cvtss_sh(in[i], _MM_FROUND_TO_NEAREST_INT);
}
void FromHalves(const uint16_t* in, size_t n, float* out) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
  for (; i < n; ++i) out[i] = _cvtsh_ss(in[i]);
}
#else
#error "ptm_sink.cpp needs F16C (-mf16c, on by default in the top-level CMakeLists)"
#endif

}  // namespace

void PtmSink::Begin(const Model& shape) {
  CheckPtmShape(shape, format_, "PTM output");
  shape_ = shape;
  planes_ = shape.CoeffPlanes();
  halves_ = HalfBuffer(static_cast<size_t>(planes_) * shape.Pixels() * 6);
  if (format_ == PtmFormat::kLrgb) colour_.assign(shape.Pixels() * 3, 0);
  band_coeffs_.clear();
  band_chroma_.clear();
  range_ = {};
  finite_ = true;
}

float* PtmSink::Coeffs(int, int rows) {
  band_coeffs_.resize(static_cast<size_t>(rows) * shape_.width * shape_.FloatsPerPixel());
  return band_coeffs_.data();
}

float* PtmSink::Chroma(int, int rows) {
  if (shape_.factoring == Factoring::kRgb) return nullptr;
  band_chroma_.resize(static_cast<size_t>(rows) * shape_.width * 3);
  return band_chroma_.data();
}

void PtmSink::Commit(int row0, int rows) {
  const int w = shape_.width, n = static_cast<int>(shape_.FloatsPerPixel());
  const bool lrgb = format_ == PtmFormat::kLrgb;
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range_rows) {
    std::vector<float> values(static_cast<size_t>(w) * 6), rounded(values.size());
    std::array<Range, 6> part{};
    bool ok = true;
    for (int r = range_rows.start; r < range_rows.end; ++r) {
      const size_t file_row = static_cast<size_t>(shape_.height - 1 - (row0 + r));
      const float* a_row = band_coeffs_.data() + static_cast<size_t>(r) * w * n;
      const float* chroma_row = lrgb ? band_chroma_.data() + static_cast<size_t>(r) * w * 3 : nullptr;
      for (int c = 0; c < planes_; ++c) {
        if (lrgb) {
          for (int x = 0; x < w; ++x) {
            const float s = LrgbChromaScale(chroma_row + x * 3);
            for (int k = 0; k < 6; ++k) values[x * 6 + k] = s * a_row[static_cast<size_t>(x) * n + k];
          }
        } else {
          for (int x = 0; x < w; ++x)
            for (int k = 0; k < 6; ++k) values[x * 6 + k] = a_row[static_cast<size_t>(x) * n + c * 6 + k];
        }
        uint16_t* dst = halves_.data() + ((static_cast<size_t>(c) * shape_.height + file_row) * w) * 6;
        ToHalves(values.data(), values.size(), dst);
        FromHalves(dst, values.size(), rounded.data());
        // Ranges of the values as stored, in output units, as Write will quantise them; over
        // 24 lanes (a multiple of the 6 terms and of the 8-float vector) so the loop vectorises.
        constexpr int kLanes = 24;
        float lo[kLanes] = {}, hi[kLanes] = {}, bad[kLanes] = {};
        const size_t count = rounded.size();
        size_t j0 = 0;
        for (; j0 + kLanes <= count; j0 += kLanes)
          for (int t = 0; t < kLanes; ++t) {
            const float u = rounded[j0 + t];
            bad[t] += std::abs(u) < kHalfMax ? 0.0f : 1.0f;  // NaN, Inf and half overflow count.
            lo[t] = std::min(lo[t], 255.0f * u);
            hi[t] = std::max(hi[t], 255.0f * u);
          }
        for (size_t j = j0; j < count; ++j) {
          const float u = rounded[j];
          ok &= std::abs(u) < kHalfMax;
          lo[j - j0] = std::min(lo[j - j0], 255.0f * u);
          hi[j - j0] = std::max(hi[j - j0], 255.0f * u);
        }
        for (int t = 0; t < kLanes; ++t) ok &= bad[t] == 0;
        for (int t = 0; t < kLanes; ++t)
          part[t % 6].lo = std::min(part[t % 6].lo, lo[t]), part[t % 6].hi = std::max(part[t % 6].hi, hi[t]);
      }
      if (lrgb) {
        uint8_t* colour = colour_.data() + file_row * w * 3;
        for (int x = 0; x < w; ++x) {
          const float s = LrgbChromaScale(chroma_row + x * 3);
          for (int c = 0; c < 3; ++c) {
            ok &= std::isfinite(chroma_row[x * 3 + c]);
            colour[x * 3 + c] = ToByte(255.0 * chroma_row[x * 3 + c] / s);
          }
        }
      }
    }
    std::lock_guard lock(mutex_);
    finite_ = finite_ && ok;
    for (int k = 0; k < 6; ++k) range_[k].lo = std::min(range_[k].lo, part[k].lo), range_[k].hi = std::max(range_[k].hi, part[k].hi);
  });
}

void PtmSink::Write(const std::filesystem::path& path) const {
  const std::string target = path.string();
  if (!finite_)
    throw InputError(target, "the fitted coefficients are not finite or exceed 65504 full scales (ill-conditioned lights?)");
  const std::array<Quantiser, 6> q = ChooseQuantisers(range_, target);
  const RowQuantiser quantise(q, range_);
  const int w = shape_.width, h = shape_.height;
  const size_t row_values = static_cast<size_t>(w) * 6;
  WriteStreamAtomic(path, [&](std::ostream& out) {
    const std::string header = PtmHeaderText(w, h, format_, q);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    // Bands of file rows, quantised in parallel, written in order: the planes are stored whole,
    // one after the other, rows bottom to top, which is the order of halves_.
    constexpr int kBandRows = 64;
    std::vector<uint8_t> band(kBandRows * row_values);
    const int total_rows = planes_ * h;
    for (int fr0 = 0; fr0 < total_rows; fr0 += kBandRows) {
      const int rows = std::min(kBandRows, total_rows - fr0);
      cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range_rows) {
        std::vector<float> values(row_values);
        for (int j = range_rows.start; j < range_rows.end; ++j) {
          FromHalves(halves_.data() + static_cast<size_t>(fr0 + j) * row_values, row_values, values.data());
          for (float& v : values) v *= 255.0f;
          quantise.Quantise(values.data(), row_values, band.data() + j * row_values);
        }
      });
      out.write(reinterpret_cast<const char*>(band.data()), static_cast<std::streamsize>(rows * row_values));
    }
    if (format_ == PtmFormat::kLrgb)
      out.write(reinterpret_cast<const char*>(colour_.data()), static_cast<std::streamsize>(colour_.size()));
  });
}

}  // namespace ptm
