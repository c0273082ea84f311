#include "register/prepare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "capture/codecs/image_io.h"

namespace ptm::reg {
namespace {
constexpr float kBlackLevel = 0.02f;  // Below this share of full scale a pixel counts as black.
constexpr float kLogFloor = 0.01f;   // Keeps log() finite in black pixels.
constexpr double kTextureSigmaPx = 1.5;  // Smoothing before the texture measure.
constexpr double kChromaDark = 0.06;     // r + g + b below this: chromaticity is noise.

constexpr int kBandRows = 16;  // Output rows converted at a time by ConvertAndShrink.

// `convert` (per pixel, to float) and then INTER_AREA resizing by `scale`. When 1 / scale is a
// whole number dividing both sides (the usual 1/2, 1/4), band by band: each output pixel is the
// mean of its own block either way, so the pixels are the same, without a full-size float
// image (50 MB for a 2048x2048 colour photograph, fresh memory every time).
template <class Convert>
cv::Mat ConvertAndShrink(const cv::Mat& image, double scale, Convert convert) {
  cv::Mat out;
  const int f = static_cast<int>(std::lround(1 / scale));
  if (scale == 1 || std::abs(1 / scale - f) > 1e-9 || image.rows % f != 0 || image.cols % f != 0) {
    cv::Mat converted;
    convert(image, &converted);
    if (scale == 1) return converted;
    cv::resize(converted, out, cv::Size(), scale, scale, cv::INTER_AREA);
    return out;
  }
  const cv::Size size(image.cols / f, image.rows / f);
  cv::Mat band;
  for (int r = 0; r < size.height; r += kBandRows) {
    const int rows = std::min(kBandRows, size.height - r);
    convert(image.rowRange(r * f, (r + rows) * f), &band);
    if (out.empty()) out.create(size, band.type());
    cv::Mat target = out.rowRange(r, r + rows);
    cv::resize(band, target, target.size(), 0, 0, cv::INTER_AREA);
  }
  return out;
}

float Percentile(std::vector<float>& v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}
}  // namespace

std::string ToString(Representation r) {
  return r == Representation::kGradient ? "gradient" : "intensity";
}

bool ParseRepresentation(const std::string& text, Representation* r) {
  if (text == "gradient") *r = Representation::kGradient;
  else if (text == "intensity") *r = Representation::kIntensity;
  else return false;
  return true;
}

// The decoding of every code value of `depth` (8 or 16 bits), full scale 1; sRGB's tables are
// made once.
std::vector<float> MakeTable(int levels, const Encoding& encoding) {
  std::vector<float> t(static_cast<size_t>(levels));
  for (int v = 0; v < levels; ++v)
    t[static_cast<size_t>(v)] = encoding.ToLinear(static_cast<float>(v / (levels - 1.0)));
  return t;
}

std::vector<float> DecodeTableOf(int depth, const Encoding& encoding) {
  const int levels = depth == CV_8U ? 256 : 65536;
  if (encoding.transfer != Transfer::kSrgb) return MakeTable(levels, encoding);
  static const std::vector<float> eight = MakeTable(256, Encoding::Srgb()),
                                  sixteen = MakeTable(65536, Encoding::Srgb());
  return depth == CV_8U ? eight : sixteen;
}

template <class T>
void Decode(const cv::Mat& in, const std::vector<float>& table, cv::Mat* out) {
  out->create(in.size(), CV_MAKETYPE(CV_32F, in.channels()));
  for (int r = 0; r < in.rows; ++r) {
    const T* s = in.ptr<T>(r);
    float* d = out->ptr<float>(r);
    for (int k = 0; k < in.cols * in.channels(); ++k) d[k] = table[s[k]];
  }
}

cv::Mat DecodeGrey(const cv::Mat& grey, const Encoding& encoding) {
  cv::Mat out(grey.size(), CV_32F);
  for (int r = 0; r < grey.rows; ++r) {
    const float* s = grey.ptr<float>(r);
    float* d = out.ptr<float>(r);
    for (int c = 0; c < grey.cols; ++c) d[c] = encoding.ToLinear(std::clamp(s[c], 0.0f, 1.0f));
  }
  return out;
}

cv::Mat ToWorkingGrey(const cv::Mat& image, double scale, const Encoding& encoding) {
  const bool decode = !encoding.IsLinear() && (image.depth() == CV_8U || image.depth() == CV_16U);
  const double full = 1.0 / FullScale(image.depth());
  const std::vector<float> table =
      decode ? DecodeTableOf(image.depth(), encoding) : std::vector<float>();
  return ConvertAndShrink(image, scale, [full, decode, &table](const cv::Mat& in, cv::Mat* out) {
    cv::Mat grey, linear;
    if (decode) {
      // Per channel, then grey: grey is a weighted sum of linear light.
      if (in.depth() == CV_8U)
        Decode<uint8_t>(in, table, &linear);
      else
        Decode<uint16_t>(in, table, &linear);
      if (linear.channels() == 3)
        cv::cvtColor(linear, *out, cv::COLOR_BGR2GRAY);
      else
        *out = linear;
      return;
    }
    if (in.channels() == 3)
      cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
    else
      grey = in;
    grey.convertTo(*out, CV_32F, full);
  });
}

std::vector<cv::Mat> FeatureImages(const cv::Mat& image, double scale) {
  const double full = 1.0 / FullScale(image.depth());
  const cv::Mat f = ConvertAndShrink(image, scale, [full](const cv::Mat& in, cv::Mat* out) {
    in.convertTo(*out, CV_32F, full);
  });
  if (f.channels() == 1) {
    cv::Mat eight;
    f.convertTo(eight, CV_8U, 255);
    return {eight};
  }
  std::vector<cv::Mat> bgr;
  cv::split(f, bgr);
  const cv::Mat sum = bgr[0] + bgr[1] + bgr[2];
  const cv::Mat dark = sum < kChromaDark;
  cv::Mat inv;
  cv::divide(1.0, cv::max(sum, kChromaDark), inv);
  std::vector<cv::Mat> out;
  for (const cv::Mat& c : {cv::Mat((bgr[2] - bgr[0]).mul(inv)),
                           cv::Mat((2 * bgr[1] - bgr[2] - bgr[0]).mul(inv))}) {
    cv::Mat chroma = c.clone();
    chroma.setTo(0, dark);
    double lo, hi;
    cv::minMaxLoc(chroma, &lo, &hi, nullptr, nullptr, ~dark);
    cv::Mat eight;
    chroma.convertTo(eight, CV_8U, 255 / std::max(hi - lo, 1e-3), -lo * 255 / std::max(hi - lo, 1e-3));
    eight.setTo(static_cast<int>(std::lround(-lo * 255 / std::max(hi - lo, 1e-3))), dark);
    out.push_back(eight);
  }
  return out;
}

double WorkingScale(cv::Size size, int work_size) {
  const int longer = std::max(size.width, size.height);
  if (work_size <= 0 || longer <= work_size) return 1;
  return static_cast<double>(work_size) / longer;
}

cv::Mat LogGradientMagnitude(const cv::Mat& grey, int blur_size, double blur_sigma) {
  cv::Mat logged, gx, gy, magnitude;
  cv::max(grey, kLogFloor, logged);
  cv::log(logged, logged);
  cv::GaussianBlur(logged, logged, cv::Size(blur_size, blur_size), blur_sigma);
  cv::Sobel(logged, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(logged, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, magnitude);
  return magnitude;
}

cv::Mat Represent(const cv::Mat& grey, Representation r) {
  if (r == Representation::kIntensity) return grey;
  return LogGradientMagnitude(grey, 5, 1.0);
}

TextureCheck CheckTexture(const cv::Mat& grey, const cv::Mat& mask, double min_contrast) {
  TextureCheck t;
  // Smoothed first, so sensor noise on a flat image does not count as texture.
  cv::Mat smooth, gx, gy, magnitude;
  cv::GaussianBlur(grey, smooth, cv::Size(0, 0), kTextureSigmaPx);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, magnitude);
  std::vector<float> values, gradients;
  long lit = 0, total = 0;
  for (int r = 1; r + 1 < grey.rows; ++r)
    for (int c = 1; c + 1 < grey.cols; ++c) {
      if (!mask.empty() && !mask.at<uint8_t>(r, c)) continue;
      const float v = grey.at<float>(r, c);
      ++total;
      if (v <= kBlackLevel) continue;
      ++lit;
      values.push_back(v);
      gradients.push_back(magnitude.at<float>(r, c));
    }
  t.lit_fraction = total ? static_cast<double>(lit) / total : 0;
  char text[160];
  if (t.lit_fraction < 0.05) {
    std::snprintf(text, sizeof(text), "black: only %.1f%% of the pixels are above %.0f%% of full scale",
                  100 * t.lit_fraction, 100 * kBlackLevel);
    t.ok = false, t.reason = text;
    return t;
  }
  const float median = Percentile(values, 0.5);
  t.contrast = Percentile(gradients, 0.9) / std::max(median, 1e-6f);
  if (t.contrast < min_contrast) {
    std::snprintf(text, sizeof(text),
                  "textureless: gradient contrast %.4f is below %.4f (nothing to register on)",
                  t.contrast, min_contrast);
    t.ok = false, t.reason = text;
  }
  return t;
}

}  // namespace ptm::reg
