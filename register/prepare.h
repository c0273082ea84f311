// What registration works on: each photograph as one grey float channel (full scale 1) at the
// working scale, the illumination-robust representations ECC and features use, and the check
// that an image has enough texture to be registered at all.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/encoding.h"

namespace ptm::reg {

// What ECC compares. Intensity is fooled by moving shading and shadows when two images are lit
// differently; gradient magnitude (of the log image, so a change of exposure cancels) much
// less; `relit` ECC compares intensities with a model relit at the image's own light.
enum class Representation { kIntensity, kGradient };
std::string ToString(Representation r);
bool ParseRepresentation(const std::string& text, Representation* r);

// BGR (or grey) photograph of any depth -> CV_32F grey, full scale 1, resized by `scale`
// (INTER_AREA; 1 leaves the size). 8- and 16-bit values are decoded from `encoding` to linear
// light first (per channel, before grey and shrinking; linear: as they are); float ones are
// linear already.
cv::Mat ToWorkingGrey(const cv::Mat& image, double scale,
                      const Encoding& encoding = Encoding::Linear());

// What keypoints are detected on: for colour photographs two chromaticity channels,
// (r - b) / (r + g + b) and (2g - r - b) / (r + g + b), which shading and cast shadows leave
// alone (they scale r, g and b together); for grey ones the grey image. 8-bit, stretched to
// their range; pixels too dark for a stable chromaticity are neutral. At the working scale.
std::vector<cv::Mat> FeatureImages(const cv::Mat& image, double scale);

// A working grey image (CV_32F, code values of `encoding`) decoded to linear light. Decoding the
// grey of a shrunk image is not exactly the shrunk grey of the decoded channels, but close: what
// --encoding auto uses once the Lambertian test has decided.
cv::Mat DecodeGrey(const cv::Mat& grey, const Encoding& encoding);

// The gradient magnitude of log(max(grey, 0.01)) after a Gaussian blur (size, sigma): moving
// shading scales intensities, which the log turns into an offset the gradient removes.
cv::Mat LogGradientMagnitude(const cv::Mat& grey, int blur_size, double blur_sigma);

// The representation of a working grey image (CV_32F).
cv::Mat Represent(const cv::Mat& grey, Representation r);

// The working scale for `size`: 1, or smaller so the longer side is at most `work_size` (0: 1).
double WorkingScale(cv::Size size, int work_size);

// Texture in a grey image: the median gradient magnitude over `mask` (or everywhere) relative to
// the median intensity, and the fraction of pixels that are neither black nor saturated.
struct TextureCheck {
  bool ok = true;
  std::string reason;        // Why not, in words ("black: ...", "textureless: ...").
  double contrast = 0;       // 90th percentile of |gradient| / median intensity.
  double lit_fraction = 0;   // Share of pixels above 2% of full scale.
};
TextureCheck CheckTexture(const cv::Mat& grey, const cv::Mat& mask, double min_contrast);

}  // namespace ptm::reg
