// Turning decoded photographs into the normalised samples the fit works on: RGB order,
// 1.0 = full scale, in the fit space (the photographs' code values, or linear light decoded
// with their encoding), non-finite values replaced.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/codecs/srgb.h"  // SrgbToLinear, LinearToSrgb (used with the decoder).
#include "capture/encoding.h"

namespace ptm {

// The space in which the model's coefficients are least squares (docs/accuracy.md, "Fit
// space"): the photographs' code values, or linear light.
enum class FitSpace { kCode, kLinear };
std::string FitSpaceName(FitSpace space);  // "code", "linear".
bool ParseFitSpace(const std::string& name, FitSpace* space);

// How the fit's sample values relate to light. Lamp falloff, flash powers and the power
// estimates are physics in linear light: a sample is divided by its irradiance as
// ToFit(ToLight(v) / irradiance), which is a plain division only when Proportional().
class SampleSpace {
 public:
  SampleSpace() = default;  // Code values of linear photographs: values are light.
  SampleSpace(Encoding encoding, FitSpace space);
  const Encoding& encoding() const { return encoding_; }
  FitSpace space() const { return space_; }
  // Fit-space values are proportional to light (linear fit space, or linear photographs).
  bool Proportional() const { return space_ == FitSpace::kLinear || encoding_.IsLinear(); }
  float ToLight(float v) const { return space_ == FitSpace::kLinear ? v : encoding_.ToLinear(v); }
  // Linear light to a fit-space value; a table (linearly interpolated, under 0.01 of an 8-bit
  // level from the curve) for light in [0, kTableTop], the curve beyond.
  float ToFit(float light) const;
  static constexpr float kTableTop = 4.0f;

 private:
  Encoding encoding_ = Encoding::Linear();
  FitSpace space_ = FitSpace::kCode;
  std::shared_ptr<const std::vector<float>> to_code_;  // Light -> code value on [0, kTableTop].
};

class SampleDecoder {
 public:
  // `depth` is the photos' depth (CV_8U, CV_16U, CV_32F); samples come out in `space`'s fit
  // space, or as linear light with `to_light`.
  SampleDecoder(int depth, const SampleSpace& space, bool to_light = false);
  // Code values as they are (v / full scale): the decoder of photographs that are light.
  explicit SampleDecoder(int depth) : SampleDecoder(depth, SampleSpace()) {}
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
  // 8-bit values decoded as v / 255 (no decoding of the encoding): what AccumulateRowU8 assumes.
  bool IsPlain8Bit() const { return depth_ == CV_8U && !decode_; }

 private:
  float Decode(float v) const { return decode_ ? encoding_.ToLinear(v) : v; }
  int depth_;
  bool decode_;              // Values go through encoding_.ToLinear.
  Encoding encoding_;
  std::vector<float> lut_;   // 8- and 16-bit: value -> normalised (and decoded) sample.
};

}  // namespace ptm
