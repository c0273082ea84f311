// Reading the photographs for the lights stage: decoding in parallel, grey crops and
// downsampled copies, per-pixel median and maximum over a stack.
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ptm::lights {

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
int DownsampleFactor(double scale);  // floor(1 / scale), at least 1.

// Per-pixel median (lower median for even counts) and maximum of equally sized single-channel
// images, as CV_32F in the input's units.
cv::Mat MedianImage(const std::vector<cv::Mat>& stack);
cv::Mat MaxImage(const std::vector<cv::Mat>& stack);

// The grey value at or above which a pixel counts as saturated (full scale 1): the top code of
// 8- and 16-bit images; never for float images.
double SaturationLevel(int depth);

// Bilinear sample of a CV_32F image at (x, y) in its own pixel coordinates; false outside.
bool SampleBilinear(const cv::Mat& image, double x, double y, double* value);

int ThreadCount(int requested);

}  // namespace ptm::lights
