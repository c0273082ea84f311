#include "publish/planes.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <mutex>

#include "render/derived.h"

namespace ptm::publish {

void PlaneValues(const Model& model, size_t pixel, const Eigen::MatrixXf& hsh_to_ptm,
                 const uint8_t* coverage, const CompactLayout& layout, float* values) {
  const size_t floats = model.FloatsPerPixel();
  const float* c = model.coeffs.data() + pixel * floats;
  for (size_t i = 0; i < floats; ++i) values[i] = c[i];
  if (layout.chroma_planes[0] >= 0)
    for (int k = 0; k < 3; ++k) values[layout.chroma_planes[k]] = model.chroma[pixel * 3 + k];
  float a[6];
  LuminancePtm(model, pixel, hsh_to_ptm, a);
  const Eigen::Vector3f n = NormalFromPtm(a);
  for (int k = 0; k < 3; ++k) values[layout.normal_planes[k]] = n[k];
  if (layout.coverage_plane >= 0)
    values[layout.coverage_plane] = coverage[pixel] != 0 ? 1.0f : 0.0f;
}

namespace {

// Every coefficient and chroma value of one pixel, in plane order (`ranged` of them).
void RangedValues(const Model& model, size_t pixel, size_t floats, bool chroma, float* v) {
  const float* c = model.coeffs.data() + pixel * floats;
  for (size_t i = 0; i < floats; ++i) v[i] = c[i];
  for (size_t k = 0; chroma && k < 3; ++k) v[floats + k] = model.chroma[pixel * 3 + k];
}

// Calls visit(state, values_of_pixel) over the valid pixels of every row of `band` and every
// `step`-th column, rows split over the threads; each thread's state is made by `make` and
// merged by `merge` under a lock.
template <typename State, typename Make, typename Visit, typename Merge>
void ForValidPixels(const Model& band, const uint8_t* coverage, int step, size_t ranged,
                    bool chroma, const Make& make, const Visit& visit, const Merge& merge) {
  std::mutex mutex;
  const size_t floats = band.FloatsPerPixel();
  cv::parallel_for_(cv::Range(0, band.height), [&](const cv::Range& rows) {
    State state = make();
    std::vector<float> v(ranged);
    for (int r = rows.start; r < rows.end; ++r)
      for (int x = 0; x < band.width; x += step) {
        const size_t pixel = static_cast<size_t>(r) * band.width + x;
        if (coverage && !coverage[pixel]) continue;
        RangedValues(band, pixel, floats, chroma, v.data());
        visit(state, v.data());
      }
    std::lock_guard<std::mutex> lock(mutex);
    merge(state);
  });
}

// Calls each(band, coverage) for every `step`-th row of the model (from row 0), read a band
// of them at a time into one reused buffer.
template <typename Each>
void ForSampledBands(ModelRows& rows, const std::vector<uint8_t>* coverage, int step,
                     const Each& each) {
  constexpr int kBandRows = 64;
  const int height = rows.Shape().height, sampled = (height + step - 1) / step;
  Model bands[2];  // The next band is read while this one is looked at.
  auto read = [&](int i) {
    rows.Read(i * step, std::min(kBandRows, sampled - i), step, &bands[i / kBandRows % 2]);
  };
  std::vector<uint8_t> band_coverage;
  if (sampled > 0) read(0);
  for (int i = 0; i < sampled; i += kBandRows) {
    std::future<void> next;  // (Its destructor waits for it, should `each` throw.)
    if (i + kBandRows < sampled) next = std::async(std::launch::async, read, i + kBandRows);
    const Model& band = bands[i / kBandRows % 2];
    each(band, BandCoverage(band, coverage, i * step, step, &band_coverage));
    if (next.valid()) next.get();
  }
}

}  // namespace

const uint8_t* BandCoverage(const Model& band, const std::vector<uint8_t>* coverage, int row0,
                            int step, std::vector<uint8_t>* storage) {
  if (!coverage && !band.has_coverage) return nullptr;
  storage->resize(band.Pixels());
  const size_t w = band.width;
  for (int r = 0; r < band.height; ++r)
    for (size_t x = 0; x < w; ++x)
      (*storage)[r * w + x] = coverage ? (*coverage)[(row0 + static_cast<size_t>(r) * step) * w + x]
                                       : (band.Empty(r * w + x) ? 0 : 1);
  return storage->data();
}

void SetPlaneRanges(ModelRows& rows, const std::vector<uint8_t>* coverage, CompactLayout* layout,
                    double clip_fraction) {
  const Model& model = rows.Shape();
  const size_t floats = model.FloatsPerPixel();
  const bool chroma = layout->chroma_planes[0] >= 0;
  const size_t ranged = floats + (chroma ? 3 : 0);
  using Range = std::pair<std::vector<float>, std::vector<float>>;
  const float big = std::numeric_limits<float>::max();
  Range range{std::vector<float>(ranged, big), std::vector<float>(ranged, -big)};
  // With clipping, every 2nd row and column: values beyond the range seen are clamped like the
  // clipped ones.
  const int step = clip_fraction > 0 ? 2 : 1;
  ForSampledBands(rows, coverage, step, [&](const Model& band, const uint8_t* band_coverage) {
    ForValidPixels<Range>(
        band, band_coverage, step, ranged, chroma, [&] { return range; },
        [&](Range& s, const float* v) {
          for (size_t i = 0; i < ranged; ++i)
            s.first[i] = std::min(s.first[i], v[i]), s.second[i] = std::max(s.second[i], v[i]);
        },
        [&](const Range& s) {
          for (size_t i = 0; i < ranged; ++i)
            range.first[i] = std::min(range.first[i], s.first[i]),
            range.second[i] = std::max(range.second[i], s.second[i]);
        });
  });
  // The range between the clip_fraction and 1 - clip_fraction quantiles, from a histogram of
  // every 4th pixel in x and y: a few outliers (a fit gone wild at a shadowed or clipped pixel)
  // no longer coarsen the steps of every other pixel. Those few are clamped.
  constexpr int kBins = 4096;
  using Histogram = std::vector<long>;
  Histogram histogram(ranged * kBins, 0);
  auto bin = [&](size_t i, float v) {
    const float lo = range.first[i], hi = range.second[i];
    return hi > lo ? std::min(kBins - 1, static_cast<int>((v - lo) / (hi - lo) * kBins)) : 0;
  };
  if (clip_fraction > 0)  // (Without clipping the histogram is not looked at.)
    ForSampledBands(rows, coverage, 4, [&](const Model& band, const uint8_t* band_coverage) {
      ForValidPixels<Histogram>(
          band, band_coverage, 4, ranged, chroma, [&] { return Histogram(ranged * kBins, 0); },
          [&](Histogram& h, const float* v) {
            for (size_t i = 0; i < ranged; ++i) ++h[i * kBins + bin(i, v[i])];
          },
          [&](const Histogram& h) {
            for (size_t i = 0; i < h.size(); ++i) histogram[i] += h[i];
          });
    });
  for (size_t i = 0; i < ranged; ++i) {
    const int plane = i < floats ? static_cast<int>(i) : layout->chroma_planes[i - floats];
    float lo = range.first[i], hi = range.second[i];
    if (lo > hi) lo = hi = 0;  // No valid pixel.
    long total = 0;
    for (int b = 0; b < kBins; ++b) total += histogram[i * kBins + b];
    const long tail = static_cast<long>(clip_fraction * total);
    if (hi > lo && tail > 0) {
      const double width = (static_cast<double>(hi) - lo) / kBins;
      int b0 = 0, b1 = kBins - 1;
      for (long seen = 0; b0 < kBins - 1 && (seen += histogram[i * kBins + b0]) <= tail;) ++b0;
      for (long seen = 0; b1 > b0 && (seen += histogram[i * kBins + b1]) <= tail;) --b1;
      const float clipped_lo = static_cast<float>(lo + b0 * width),
                  clipped_hi = static_cast<float>(lo + (b1 + 1) * width);
      lo = std::max(lo, clipped_lo), hi = std::min(hi, clipped_hi);
    }
    layout->planes[plane].bias = lo;
    layout->planes[plane].scale = static_cast<double>(hi) - lo;
  }
}

void QuantiseImages(const Model& model, const uint8_t* coverage, const CompactLayout& layout,
                    std::vector<cv::Mat>* images_out) {
  std::vector<cv::Mat>& images = *images_out;
  images.resize(layout.images.size());
  std::vector<bool> is_low_image(layout.images.size(), false);
  for (const CompactImage& image : layout.images)
    if (image.low_image >= 0) is_low_image[image.low_image] = true;
  for (size_t i = 0; i < layout.images.size(); ++i) {
    const int channels = layout.images[i].planes.size() == 1 ? 1 : 3;
    if (is_low_image[i])
      images[i].release();  // Its bytes travel in the 16-bit image.
    else  // Every byte is written below: no zero fill; the same size and type is kept as is.
      images[i].create(model.height, model.width,
                       layout.images[i].low_image >= 0 ? CV_16UC(channels) : CV_8UC(channels));
  }
  // Per image: its planes' quantisers (8 bits, or 16 with 65535 steps), taken out of the loop.
  struct Target {
    int image = 0, channels = 1, planes = 0;
    bool wide = false;
    int plane[3] = {0, 0, 0};
    float bias[3] = {0, 0, 0}, factor[3] = {0, 0, 0};
  };
  std::vector<Target> targets;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].empty()) continue;
    Target t;
    t.image = static_cast<int>(i), t.channels = images[i].channels();
    t.wide = images[i].depth() == CV_16U;
    t.planes = static_cast<int>(layout.images[i].planes.size());
    for (int k = 0; k < t.planes; ++k) {
      const CompactPlane& p = layout.planes[layout.images[i].planes[k]];
      t.plane[k] = layout.images[i].planes[k];
      t.bias[k] = static_cast<float>(p.bias);
      t.factor[k] = p.scale > 0 ? static_cast<float>((t.wide ? 65535.0 : 255.0) / p.scale) : 0.0f;
    }
    targets.push_back(t);
  }
  const Eigen::MatrixXf to_ptm = HshToPtmMatrix(model.basis);
  cv::parallel_for_(cv::Range(0, model.height), [&](const cv::Range& rows) {
    std::vector<float> values(layout.planes.size());
    std::vector<unsigned char*> dst(targets.size());
    for (int r = rows.start; r < rows.end; ++r) {
      for (size_t j = 0; j < targets.size(); ++j) dst[j] = images[targets[j].image].ptr(r);
      for (int x = 0; x < model.width; ++x) {
        PlaneValues(model, static_cast<size_t>(r) * model.width + x, to_ptm, coverage, layout,
                    values.data());
        for (size_t j = 0; j < targets.size(); ++j) {
          const Target& t = targets[j];
          if (t.wide) {
            uint16_t* out = reinterpret_cast<uint16_t*>(dst[j]) + x * t.channels;
            for (int k = 0; k < t.planes; ++k)
              out[k] = static_cast<uint16_t>(std::clamp(
                  std::nearbyint((values[t.plane[k]] - t.bias[k]) * t.factor[k]), 0.0f, 65535.0f));
            for (int k = t.planes; k < t.channels; ++k) out[k] = 0;
          } else {
            unsigned char* out = dst[j] + x * t.channels;
            for (int k = 0; k < t.planes; ++k)
              out[k] = static_cast<unsigned char>(std::clamp(
                  std::nearbyint((values[t.plane[k]] - t.bias[k]) * t.factor[k]), 0.0f, 255.0f));
            for (int k = t.planes; k < t.channels; ++k) out[k] = 0;  // Unused.
          }
        }
      }
    }
  });
}

}  // namespace ptm::publish
