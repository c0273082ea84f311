#include "fit/samples.h"

#include <cmath>


namespace ptm {

std::string FitSpaceName(FitSpace space) { return space == FitSpace::kLinear ? "linear" : "code"; }

bool ParseFitSpace(const std::string& name, FitSpace* space) {
  if (name == "code") return *space = FitSpace::kCode, true;
  if (name == "linear") return *space = FitSpace::kLinear, true;
  return false;
}

namespace {
constexpr int kToCodeSteps = 16384;  // Table steps over [0, kTableTop]: 1/4096 of full scale.
}  // namespace

SampleSpace::SampleSpace(Encoding encoding, FitSpace space) : encoding_(std::move(encoding)), space_(space) {
  if (Proportional()) return;
  auto table = std::make_shared<std::vector<float>>(kToCodeSteps + 1);
  for (int i = 0; i <= kToCodeSteps; ++i) (*table)[i] = encoding_.ToCode(kTableTop * i / kToCodeSteps);
  to_code_ = std::move(table);
}

float SampleSpace::ToFit(float light) const {
  if (Proportional()) return light;
  if (!(light >= 0) || light >= kTableTop) return encoding_.ToCode(light);
  const float x = light * (kToCodeSteps / kTableTop);
  const int i = static_cast<int>(x);
  const float t = x - i;
  const std::vector<float>& table = *to_code_;
  return table[i] + t * (table[i + 1] - table[i]);
}

SampleDecoder::SampleDecoder(int depth, const SampleSpace& space, bool to_light)
    : depth_(depth),
      decode_((to_light || space.space() == FitSpace::kLinear) && !space.encoding().IsLinear()),
      encoding_(space.encoding()) {
  if (depth == CV_8U || depth == CV_16U) {
    const int levels = depth == CV_8U ? 256 : 65536;
    lut_.resize(levels);
    for (int i = 0; i < levels; ++i) lut_[i] = Decode(static_cast<float>(i) / (levels - 1));
  }
}

long SampleDecoder::Row(const cv::Mat& image, int r, float* out) const { return Pixels(image, r, 0, image.cols, out); }

long SampleDecoder::Pixels(const cv::Mat& image, int r, int x0, int x1, float* out) const {
  const int cn = image.channels();
  long bad = 0;
  // Element j of the image's pixel (BGR for colour) is channel cn - 1 - j (RGB) of ours.
  auto put = [&](int x, int j, float v) { out[(x - x0) * cn + (cn == 3 ? 2 - j : j)] = v; };
  for (int x = x0; x < x1; ++x)
    for (int j = 0; j < cn; ++j) {
      const int i = x * cn + j;
      if (depth_ == CV_8U) {
        put(x, j, lut_[image.ptr<uint8_t>(r)[i]]);
      } else if (depth_ == CV_16U) {
        put(x, j, lut_[image.ptr<uint16_t>(r)[i]]);
      } else {
        float v = image.ptr<float>(r)[i];
        if (!std::isfinite(v)) v = 0, ++bad;
        put(x, j, Decode(v));
      }
    }
  return bad;
}

long SampleDecoder::RowInterleaved(const cv::Mat& image, int r, float* __restrict out) const {
  const int n = image.cols * image.channels();
  // The same division as the table (lut_[i] = i / (levels - 1)), so the values are identical.
  if (depth_ == CV_8U && !decode_) {
    const uint8_t* __restrict p = image.ptr<uint8_t>(r);
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(p[i]) / 255.0f;
  } else if (depth_ == CV_16U && !decode_) {
    const uint16_t* __restrict p = image.ptr<uint16_t>(r);
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(p[i]) / 65535.0f;
  } else if (depth_ == CV_8U) {
    const uint8_t* p = image.ptr<uint8_t>(r);
    for (int i = 0; i < n; ++i) out[i] = lut_[p[i]];
  } else if (depth_ == CV_16U) {
    const uint16_t* p = image.ptr<uint16_t>(r);
    for (int i = 0; i < n; ++i) out[i] = lut_[p[i]];
  } else {
    long bad = 0;
    const float* p = image.ptr<float>(r);
    for (int i = 0; i < n; ++i) {
      float v = p[i];
      if (!std::isfinite(v)) v = 0, ++bad;
      out[i] = Decode(v);
    }
    return bad;
  }
  return 0;
}

long SampleDecoder::RowPlanar(const cv::Mat& image, int r, float* out) const {
  const int cn = image.channels(), w = image.cols;
  // Plane of channel c: BGR in memory, so R (plane 0) is element 2 of each pixel.
  auto source = [cn](int c) { return cn == 3 ? 2 - c : c; };
  long bad = 0;
  for (int c = 0; c < cn; ++c) {
    float* __restrict dst = out + static_cast<size_t>(c) * w;
    const int s = source(c);
    if (depth_ == CV_8U) {
      const uint8_t* p = image.ptr<uint8_t>(r) + s;
      for (int x = 0; x < w; ++x) dst[x] = lut_[p[x * cn]];
    } else if (depth_ == CV_16U) {
      const uint16_t* p = image.ptr<uint16_t>(r) + s;
      for (int x = 0; x < w; ++x) dst[x] = lut_[p[x * cn]];
    } else {
      const float* p = image.ptr<float>(r) + s;
      for (int x = 0; x < w; ++x) {
        float v = p[x * cn];
        if (!std::isfinite(v)) v = 0, ++bad;
        dst[x] = Decode(v);
      }
    }
  }
  return bad;
}

}  // namespace ptm
