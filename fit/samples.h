// Turning decoded photographs into the normalised samples the fit works on: RGB order,
// 1.0 = full scale, optionally decoded from sRGB to linear light, non-finite values replaced.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "capture/codecs/srgb.h"  // SrgbToLinear, LinearToSrgb (used with the decoder).

namespace ptm {

class SampleDecoder {
 public:
  // `depth` is the photos' depth (CV_8U, CV_16U, CV_32F); `linear` decodes sRGB.
  SampleDecoder(int depth, bool linear);
  // Writes image.cols * image.channels() floats for row `r` (RGB order for colour images).
  // Returns the number of NaN/Inf values replaced by 0.
  long Row(const cv::Mat& image, int r, float* out) const;
  // The same for pixels [x0, x1) of row `r` only.
  long Pixels(const cv::Mat& image, int r, int x0, int x1, float* out) const;
  // The same as planes: out[c * image.cols + x] for channel c (R, G, B for colour images).
  long RowPlanar(const cv::Mat& image, int r, float* out) const;
  // The same in the image's own interleaved order (BGR for colour images): out[x * cn + j]
  // is element j of pixel x. No deinterleaving, so 8- and 16-bit rows convert vectorised.
  long RowInterleaved(const cv::Mat& image, int r, float* out) const;
  // 8-bit values decoded as v / 255 (no sRGB decoding): what AccumulateRowU8 assumes.
  bool IsPlain8Bit() const { return depth_ == CV_8U && !linear_; }

 private:
  int depth_;
  bool linear_;
  std::vector<float> lut_;  // 8- and 16-bit: value -> normalised (and linearised) sample.
};

}  // namespace ptm
