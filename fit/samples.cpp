#include "fit/samples.h"

#include <cmath>
#include <thread>

#include "capture/error.h"
#include "capture/image_io.h"

namespace ptm {

float SrgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float v) {
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

SampleDecoder::SampleDecoder(int depth, bool linear) : depth_(depth), linear_(linear) {
  if (depth == CV_8U || depth == CV_16U) {
    const int levels = depth == CV_8U ? 256 : 65536;
    lut_.resize(levels);
    for (int i = 0; i < levels; ++i) {
      float v = static_cast<float>(i) / (levels - 1);
      lut_[i] = linear ? SrgbToLinear(v) : v;
    }
  }
}

long SampleDecoder::Row(const cv::Mat& image, int r, float* out) const {
  const int cn = image.channels(), w = image.cols;
  long bad = 0;
  auto put = [&](int x, int c, float v) { out[x * cn + (cn == 3 ? 2 - c : c)] = v; };
  if (depth_ == CV_8U) {
    const uint8_t* p = image.ptr<uint8_t>(r);
    for (int i = 0; i < w * cn; ++i) put(i / cn, i % cn, lut_[p[i]]);
  } else if (depth_ == CV_16U) {
    const uint16_t* p = image.ptr<uint16_t>(r);
    for (int i = 0; i < w * cn; ++i) put(i / cn, i % cn, lut_[p[i]]);
  } else {
    const float* p = image.ptr<float>(r);
    for (int i = 0; i < w * cn; ++i) {
      float v = p[i];
      if (!std::isfinite(v)) v = 0, ++bad;
      put(i / cn, i % cn, linear_ ? SrgbToLinear(v) : v);
    }
  }
  return bad;
}

std::vector<cv::Mat> DecodeBatch(const std::vector<std::filesystem::path>& paths, size_t first,
                                 size_t count, cv::Size size, int expected_type) {
  std::vector<cv::Mat> images(count);
  std::vector<std::string> errors(count);
  auto decode = [&](size_t i) {
    try {
      cv::Mat m = ReadImage(paths[first + i]);
      if (m.size() != size)
        errors[i] = paths[first + i].string() + ": size " + std::to_string(m.cols) + "x" +
                    std::to_string(m.rows) + " differs from the first image's " +
                    std::to_string(size.width) + "x" + std::to_string(size.height);
      else if (m.type() != expected_type)
        errors[i] = paths[first + i].string() + ": bit depth or channel count differs from the first image";
      images[i] = std::move(m);
    } catch (const InputError& e) {
      errors[i] = e.what();
    }
  };
  // One thread per image of the batch: JPEG and PNG decoding is single-threaded in OpenCV.
  std::vector<std::thread> threads;
  for (size_t i = 1; i < count; ++i) threads.emplace_back(decode, i);
  if (count > 0) decode(0);
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors)
    if (!e.empty()) throw InputError(e);
  return images;
}

}  // namespace ptm
