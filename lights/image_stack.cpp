#include "lights/image_stack.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"

namespace ptm::lights {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The brightest channel of `image` (any depth, 1 or 3 channels) as CV_32F, full scale 1.
cv::Mat BrightestChannel(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else {
    std::vector<cv::Mat> planes;
    cv::split(image, planes);
    grey = cv::max(planes[0], planes[1]);
    for (size_t k = 2; k < planes.size(); ++k) grey = cv::max(grey, planes[k]);
  }
  cv::Mat out;
  grey.convertTo(out, CV_32F, 1.0 / FullScale(image.depth()));
  return out;
}

}  // namespace

Encoding LightsEncoding(const Capture& capture, int depth) {
  if (capture.encoding) return *capture.encoding;
  if (depth == CV_32F || depth == CV_64F || depth == CV_16F)
    return Encoding::Linear("assumed: float images hold linear light");
  return Encoding::Srgb("assumed: 8- and 16-bit photographs are sRGB unless the manifest says");
}

LinearDecoder::LinearDecoder(const Encoding& encoding, int depth)
    : encoding_(encoding), depth_(depth) {
  if (depth == CV_8U || depth == CV_16U)
    table_ = encoding.DecodeTable(static_cast<int>(FullScale(depth)) + 1);
}

double LinearDecoder::Linear(double code) const {
  return encoding_.ToLinear(static_cast<float>(code));
}

double LinearDecoder::QuantumAtBlack() const {
  if (table_.empty()) return 0;
  return table_[1] - table_[0];
}

void LinearDecoder::Apply(cv::Mat* grey) const {
  if (encoding_.IsLinear()) return;
  const double fs = FullScale(depth_);
  const int last = static_cast<int>(table_.size()) - 1;
  for (int r = 0; r < grey->rows; ++r) {
    float* p = grey->ptr<float>(r);
    for (int c = 0; c < grey->cols; ++c) {
      if (!std::isfinite(p[c])) continue;
      if (table_.empty()) {
        p[c] = encoding_.ToLinear(p[c]);
      } else {
        const int code = std::clamp(static_cast<int>(std::lround(p[c] * fs)), 0, last);
        p[c] = table_[static_cast<size_t>(code)];
      }
    }
  }
}

ValidMasks::ValidMasks(const Capture& capture, cv::Size size) : size_(size) {
  for (size_t i = 0; i < capture.images.size(); ++i) paths_.push_back(capture.ValidMaskOf(i));
}

cv::Mat ValidMasks::Of(size_t i) {
  const std::filesystem::path& path = paths_.at(i);
  if (path.empty()) return {};
  std::lock_guard lock(mutex_);
  auto it = read_.find(path);
  if (it != read_.end()) return it->second;
  cv::Mat mask = ReadImage(path);
  if (mask.size() != size_)
    throw InputError(path.string(), "valid mask of size " + std::to_string(mask.cols) + "x" +
                                        std::to_string(mask.rows) + ", not the images' " +
                                        std::to_string(size_.width) + "x" +
                                        std::to_string(size_.height));
  if (mask.channels() > 1) {
    std::vector<cv::Mat> planes;
    cv::split(mask, planes);
    mask = planes[0];
  }
  cv::Mat valid = mask != 0;
  read_[path] = valid;
  return valid;
}

void MaskInvalid(const cv::Mat& mask, const cv::Rect& rect, cv::Mat* grey) {
  if (mask.empty()) return;
  const cv::Mat m = mask(rect & cv::Rect(0, 0, mask.cols, mask.rows));
  for (int r = 0; r < grey->rows && r < m.rows; ++r) {
    const uint8_t* v = m.ptr<uint8_t>(r);
    float* p = grey->ptr<float>(r);
    for (int c = 0; c < grey->cols && c < m.cols; ++c)
      if (!v[c]) p[c] = std::numeric_limits<float>::quiet_NaN();
  }
}

int ThreadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

DecodeTimes ForEachImage(const std::vector<std::filesystem::path>& paths,
                         const std::vector<int>& which, cv::Size size, int threads,
                         const std::string& label, bool quiet,
                         const std::function<void(int, const cv::Mat&)>& process) {
  const auto start = std::chrono::steady_clock::now();
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::exception_ptr error;
  size_t error_at = which.size();
  double decode_s = 0, process_s = 0;
  Progress progress(label, static_cast<long>(which.size()), quiet);
  auto worker = [&] {
    double decode = 0, work = 0;
    for (size_t k = next++; k < which.size(); k = next++) {
      const int i = which[k];
      try {
        auto t0 = std::chrono::steady_clock::now();
        cv::Mat image = ReadImage(paths[static_cast<size_t>(i)]);
        decode += Seconds(t0);
        if (!size.empty() && image.size() != size)
          throw InputError(paths[static_cast<size_t>(i)].string(),
                           "size " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                               " differs from the first image's " + std::to_string(size.width) +
                               "x" + std::to_string(size.height));
        auto t1 = std::chrono::steady_clock::now();
        process(i, image);
        work += Seconds(t1);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (k < error_at) error_at = k, error = std::current_exception();
        next = which.size();  // Stop early: the run fails anyway.
      }
      progress.Advance();
    }
    std::lock_guard lock(mutex);
    decode_s += decode, process_s += work;
  };
  std::vector<std::thread> helpers;
  const int n = std::min(ThreadCount(threads), static_cast<int>(std::max<size_t>(1, which.size())));
  for (int t = 1; t < n; ++t) helpers.emplace_back(worker);
  worker();
  for (std::thread& t : helpers) t.join();
  if (error) std::rethrow_exception(error);
  return {decode_s, process_s, Seconds(start)};
}

cv::Mat GreyCrop(const cv::Mat& image, const cv::Rect& rect) {
  return BrightestChannel(image(rect & cv::Rect(0, 0, image.cols, image.rows)));
}

int DownsampleFactor(double scale) {
  return std::max(1, static_cast<int>(std::floor(1 / scale + 1e-9)));
}

namespace {

// Sums k rows into a float row (vectorised), then k columns per channel and keeps the
// brightest channel. Single-threaded on purpose: callers decode one image per thread, and
// OpenCV's own threads inside resize() stall when the cores are busy (1 ms idle, 30 ms loaded).
template <typename T>
void BlockMaxRows(const cv::Mat& image, int k, float to_16u, cv::Mat* out) {
  const int channels = image.channels(), cols = out->cols, width = cols * k * channels;
  std::vector<float> acc(static_cast<size_t>(width));
  const float norm = to_16u / static_cast<float>(k * k);
  for (int r = 0; r < out->rows; ++r) {
    const T* first = image.ptr<T>(r * k);
    for (int x = 0; x < width; ++x) acc[static_cast<size_t>(x)] = static_cast<float>(first[x]);
    for (int i = 1; i < k; ++i) {
      const T* src = image.ptr<T>(r * k + i);
      for (int x = 0; x < width; ++x) acc[static_cast<size_t>(x)] += static_cast<float>(src[x]);
    }
    uint16_t* dst = out->ptr<uint16_t>(r);
    for (int c = 0; c < cols; ++c) {
      float best = 0;
      for (int ch = 0; ch < channels; ++ch) {
        float sum = 0;
        for (int j = 0; j < k; ++j) sum += acc[static_cast<size_t>((c * k + j) * channels + ch)];
        best = ch == 0 ? sum : std::max(best, sum);
      }
      dst[c] = std::min<uint16_t>(kInvalid16 - 1, cv::saturate_cast<uint16_t>(best * norm));
    }
  }
}

}  // namespace

cv::Mat GreyDownsampled(const cv::Mat& image, double scale) {
  const int k = DownsampleFactor(scale);
  cv::Mat out(std::max(1, image.rows / k), std::max(1, image.cols / k), CV_16U);
  const float to_16u = static_cast<float>(65535.0 / FullScale(image.depth()));
  switch (image.depth()) {
    case CV_8U:
      BlockMaxRows<uint8_t>(image, k, to_16u, &out);
      break;
    case CV_16U:
      BlockMaxRows<uint16_t>(image, k, to_16u, &out);
      break;
    case CV_32F:
      BlockMaxRows<float>(image, k, to_16u, &out);
      break;
    default:
      throw InputError("lights: detection reads 8-bit, 16-bit and float images only");
  }
  return out;
}

cv::Mat GreyDownsampled(const cv::Mat& image, double scale, const cv::Mat& mask) {
  cv::Mat out = GreyDownsampled(image, scale);
  if (mask.empty()) return out;
  const int k = DownsampleFactor(scale);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c)
      if (cv::countNonZero(mask(cv::Rect(c * k, r * k, k, k))) < k * k)
        out.at<uint16_t>(r, c) = kInvalid16;
  return out;
}

cv::Mat MedianImage(const std::vector<cv::Mat>& stack) {
  CV_Assert(!stack.empty());
  const cv::Size size = stack[0].size();
  const bool sentinel = stack[0].depth() == CV_16U;
  cv::Mat out(size, CV_32F);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    std::vector<float> values(stack.size());
    std::vector<cv::Mat> row(stack.size());
    for (int r = rows.start; r < rows.end; ++r) {
      for (size_t k = 0; k < stack.size(); ++k) stack[k].row(r).convertTo(row[k], CV_32F);
      float* dst = out.ptr<float>(r);
      for (int c = 0; c < size.width; ++c) {
        size_t n = 0;
        for (size_t k = 0; k < stack.size(); ++k) {
          const float v = row[k].ptr<float>(0)[c];
          if (std::isfinite(v) && !(sentinel && v == kInvalid16)) values[n++] = v;
        }
        if (n == 0) {
          dst[c] = std::numeric_limits<float>::quiet_NaN();
          continue;
        }
        auto mid = values.begin() + static_cast<long>((n - 1) / 2);
        std::nth_element(values.begin(), mid, values.begin() + static_cast<long>(n));
        dst[c] = *mid;
      }
    }
  });
  return out;
}

cv::Mat MaxImage(const std::vector<cv::Mat>& stack) {
  CV_Assert(!stack.empty());
  const bool sentinel = stack[0].depth() == CV_16U;
  cv::Mat out(stack[0].size(), CV_32F, cv::Scalar(-HUGE_VALF));
  cv::Mat f;
  for (const cv::Mat& image : stack) {
    image.convertTo(f, CV_32F);
    for (int r = 0; r < f.rows; ++r) {
      const float* v = f.ptr<float>(r);
      float* o = out.ptr<float>(r);
      for (int c = 0; c < f.cols; ++c)
        if (std::isfinite(v[c]) && !(sentinel && v[c] == kInvalid16)) o[c] = std::max(o[c], v[c]);
    }
  }
  out.setTo(std::numeric_limits<float>::quiet_NaN(), out == -HUGE_VALF);
  return out;
}

double SaturationLevel(int depth) {
  if (depth == CV_32F || depth == CV_64F || depth == CV_16F) return HUGE_VAL;
  return 1 - 0.5 / FullScale(depth);
}

bool SampleBilinear(const cv::Mat& image, double x, double y, double* value) {
  if (!(x >= 0 && y >= 0 && x <= image.cols - 1 && y <= image.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const double fx = x - x0, fy = y - y0;
  const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y1);
  *value = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
  return true;
}

}  // namespace ptm::lights
