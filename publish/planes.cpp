#include "publish/planes.h"

#include <algorithm>
#include <cmath>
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
  if (layout.coverage_plane >= 0) values[layout.coverage_plane] = coverage[pixel] != 0 ? 1.0f : 0.0f;
}

int Quantise(const CompactPlane& p, float value) {
  if (!(p.scale > 0)) return 0;
  const double q = std::round((value - p.bias) / p.scale * 255.0);
  return static_cast<int>(std::clamp(q, 0.0, 255.0));
}

void SetPlaneRanges(const Model& model, const uint8_t* coverage, CompactLayout* layout) {
  const size_t floats = model.FloatsPerPixel();
  const bool chroma = layout->chroma_planes[0] >= 0;
  const size_t ranged = floats + (chroma ? 3 : 0);
  std::vector<float> lo(ranged, std::numeric_limits<float>::max()), hi(ranged, -std::numeric_limits<float>::max());
  std::mutex mutex;
  cv::parallel_for_(cv::Range(0, model.height), [&](const cv::Range& rows) {
    std::vector<float> l(ranged, std::numeric_limits<float>::max()), h(ranged, -std::numeric_limits<float>::max());
    for (int r = rows.start; r < rows.end; ++r)
      for (int x = 0; x < model.width; ++x) {
        const size_t pixel = static_cast<size_t>(r) * model.width + x;
        if (coverage && !coverage[pixel]) continue;
        const float* c = model.coeffs.data() + pixel * floats;
        for (size_t i = 0; i < floats; ++i) l[i] = std::min(l[i], c[i]), h[i] = std::max(h[i], c[i]);
        for (size_t k = 0; chroma && k < 3; ++k) {
          const float v = model.chroma[pixel * 3 + k];
          l[floats + k] = std::min(l[floats + k], v), h[floats + k] = std::max(h[floats + k], v);
        }
      }
    std::lock_guard<std::mutex> lock(mutex);
    for (size_t i = 0; i < ranged; ++i) lo[i] = std::min(lo[i], l[i]), hi[i] = std::max(hi[i], h[i]);
  });
  for (size_t i = 0; i < ranged; ++i) {
    const int plane = i < floats ? static_cast<int>(i) : layout->chroma_planes[i - floats];
    if (lo[i] > hi[i]) lo[i] = hi[i] = 0;  // No valid pixel.
    layout->planes[plane].bias = lo[i];
    layout->planes[plane].scale = static_cast<double>(hi[i]) - lo[i];
  }
}

std::vector<cv::Mat> QuantiseImages(const Model& model, const uint8_t* coverage, const CompactLayout& layout) {
  std::vector<cv::Mat> images;
  for (const CompactImage& image : layout.images)
    images.emplace_back(model.height, model.width, CV_8UC(image.planes.size() == 1 ? 1 : 3), cv::Scalar::all(0));
  const Eigen::MatrixXf to_ptm = HshToPtmMatrix(model.basis);
  cv::parallel_for_(cv::Range(0, model.height), [&](const cv::Range& rows) {
    std::vector<float> values(layout.planes.size());
    for (int r = rows.start; r < rows.end; ++r) {
      std::vector<unsigned char*> dst;
      for (cv::Mat& m : images) dst.push_back(m.ptr<unsigned char>(r));
      for (int x = 0; x < model.width; ++x) {
        PlaneValues(model, static_cast<size_t>(r) * model.width + x, to_ptm, coverage, layout, values.data());
        for (size_t i = 0; i < images.size(); ++i) {
          const std::vector<int>& planes = layout.images[i].planes;
          const int channels = images[i].channels();
          for (size_t k = 0; k < planes.size(); ++k)
            dst[i][x * channels + k] = static_cast<unsigned char>(Quantise(layout.planes[planes[k]], values[planes[k]]));
        }
      }
    }
  });
  return images;
}

}  // namespace ptm::publish
