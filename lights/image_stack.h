// Reading the photographs for the lights stage: decoding in parallel, grey crops and
// downsampled copies, per-pixel median and maximum over a stack.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/encoding.h"
#include "capture/manifest.h"

namespace ptm::lights {

// How the lights stage reads the capture's pixels: the manifest's encoding when it states one;
// else linear for float images and sRGB for 8- and 16-bit ones, marked assumed. (One function,
// so that the shared encoding detector, file tags and a Lambertian test, can replace the
// fallback.)
Encoding LightsEncoding(const Capture& capture, int depth);

// Normalised code values (0..1, as GreyCrop's brightest channel) to linear light: a table for
// 8- and 16-bit images, the curve for float ones.
class LinearDecoder {
 public:
  LinearDecoder(const Encoding& encoding, int depth);
  void Apply(cv::Mat* grey) const;  // CV_32F, in place; NaN stays NaN.
  double Linear(double code) const;
  // The linear size of one code step at black: the quantisation, the least noise a pixel has.
  double QuantumAtBlack() const;
  const Encoding& encoding() const { return encoding_; }

 private:
  Encoding encoding_;
  int depth_;
  std::vector<float> table_;
};

// The validity masks of a capture's images (Capture::ValidMaskOf), each read once.
class ValidMasks {
 public:
  ValidMasks(const Capture& capture, cv::Size size);
  // Image i's mask (CV_8U, nonzero valid), or empty when every pixel is valid. Thread-safe.
  // Throws InputError for an unreadable mask or one of another size.
  cv::Mat Of(size_t i);

 private:
  std::vector<std::filesystem::path> paths_;
  cv::Size size_;
  std::mutex mutex_;
  std::map<std::filesystem::path, cv::Mat> read_;
};

// Sets the pixels of `grey` (CV_32F, at `rect` of the image) that `mask` marks invalid to NaN.
void MaskInvalid(const cv::Mat& mask, const cv::Rect& rect, cv::Mat* grey);

// The value a detection copy (CV_16U) holds where a block has an invalid pixel; valid values
// stop one below it.
inline constexpr uint16_t kInvalid16 = 65535;

struct DecodeTimes {
  double decode_s = 0;   // Summed over images: ReadImage only.
  double process_s = 0;  // Summed over images: the callback.
  double wall_s = 0;
};

// Decodes `paths[i]` for every i in `which` with `threads` workers and calls
// `process(i, image)` (from several threads at once; the callback must be thread-safe).
// Throws the first InputError (unreadable, or a size other than `size` when size is not empty).
DecodeTimes ForEachImage(const std::vector<std::filesystem::path>& paths,
                         const std::vector<int>& which, cv::Size size, int threads,
                         const std::string& label, bool quiet,
                         const std::function<void(int, const cv::Mat&)>& process);

// The brightest channel of `image` over `rect`, as CV_32F with full scale 1. Using the
// brightest channel keeps a pixel saturated in any channel saturated.
cv::Mat GreyCrop(const cv::Mat& image, const cv::Rect& rect);

// The brightest channel of k x k block means, k = DownsampleFactor(scale), as CV_16U with
// full scale 65535; low-res pixel j covers image pixels j k .. j k + k - 1 (its centre maps to
// (j + 0.5) k - 0.5). Rows and columns past the last whole block are dropped.
cv::Mat GreyDownsampled(const cv::Mat& image, double scale);
// The same with the blocks that hold an invalid pixel of `mask` (empty: none) set to kInvalid16.
cv::Mat GreyDownsampled(const cv::Mat& image, double scale, const cv::Mat& mask);
int DownsampleFactor(double scale);  // floor(1 / scale), at least 1.

// Per-pixel median (lower median for even counts) and maximum of equally sized single-channel
// images, as CV_32F in the input's units, over the valid values only (NaN in float images,
// kInvalid16 in 16-bit ones are not; NaN where no image has a valid value).
cv::Mat MedianImage(const std::vector<cv::Mat>& stack);
cv::Mat MaxImage(const std::vector<cv::Mat>& stack);

// The grey value at or above which a pixel counts as saturated (full scale 1): the top code of
// 8- and 16-bit images; never for float images.
double SaturationLevel(int depth);

// Bilinear sample of a CV_32F image at (x, y) in its own pixel coordinates; false outside.
bool SampleBilinear(const cv::Mat& image, double x, double y, double* value);

int ThreadCount(int requested);

}  // namespace ptm::lights
