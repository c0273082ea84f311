// The lens's point spread (docs/simulator.md, `blur`). A camera's lens blurs the light before
// the sensor's pixels integrate it, so a lamp's disc smaller than a pixel spreads from where in
// its pixel it lies. Blurring the rendered pixels instead would spread it from the pixel's
// centre, whatever its place: a highlight that clings to the pixel grid, which no photograph
// shows. So every chrome lamp's disc is measured apart (ChromePixel's LampPart) and spread
// exactly; the rest of the image, smooth on a pixel's scale, is blurred as pixels.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "capture/sim/scene.h"
#include "capture/sim/spheres.h"

namespace ptm::sim {

// How far the blur reaches (px): its kernel's half width, ceil(4 sigma).
inline int BlurReachPx(const BlurSpec& blur) {
  return static_cast<int>(std::ceil(4 * blur.sigma_px));
}

// One lamp disc's part of pixel (col, row), as ChromePixel measured it.
struct LampSplat {
  int row = 0, col = 0;
  LampPart part;
};

// The passes between drawing and blurring (flash power, vignetting, exposure) scale each pixel;
// `gains` (CV_32FC3, the image's size) holds 1 at every splat's pixel, put through the same
// passes, and so each splat's factor. The image holds every splat (part.value x gain), as a
// sharp image would; the blur takes them out, blurs the rest (a Gaussian of sigma_px, the border
// reflected) and puts each back as the Gaussian of variance sigma_px^2 + its disc's own spread
// about its centroid, integrated over each pixel (what falls outside `image` is lost).
void ApplyLensBlur(const BlurSpec& blur, const std::vector<LampSplat>& splats, const cv::Mat& gains,
                   cv::Mat* image);

// `gains` for `splats`: zeros with 1 in every channel at each splat's pixel.
void SplatGains(const std::vector<LampSplat>& splats, cv::Size size, cv::Mat* gains);

}  // namespace ptm::sim
