// `--input auto` (steps.h): whether the photographs' values are linear light or sRGB-encoded,
// decided by the data. The relit model is Lambertian-like, in linear light, and registration
// in the wrong one is 3 to 10 times less accurate (docs/register.md). The samples of a coarse
// copy, taken with the transforms found so far, go through the Lambertian test every stage
// shares (capture/encoding_test.h).
#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "capture/encoding_test.h"
#include "register/prepare.h"
#include "register/relit.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kCoarsePx = kLambertianTestPx;  // Longer side of the copies compared.
}  // namespace

void ChooseEncoding(Work& w, std::vector<RelitImage>& images, const RelitOptions& options) {
  if (w.options->input != "auto") {
    w.input_used = w.options->input;
    return;
  }
  w.input_used = "linear";
  if (!w.encoded) {
    w.encoding_report = "input: float photographs, linear light";
    return;
  }
  int down = 0;
  for (int longer = std::max(w.grey.front().cols, w.grey.front().rows); longer > kCoarsePx; longer /= 2) ++down;
  const double f = 1.0 / (1 << down);
  std::vector<RelitImage> linear = images;
  cv::Mat mask = w.mask;
  for (int k = 0; k < down; ++k) cv::pyrDown(mask, mask);
  mask = mask > 127;
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat g = images[i].grey;
    for (int k = 0; k < down; ++k) cv::pyrDown(g, g);
    linear[i].grey = g;
    linear[i].reference_from_image = PyramidTransform(images[i].reference_from_image, f);
  }
  SampleMatrix y_linear;
  std::vector<Eigen::Vector3d> lights;
  SampleCommon(linear, mask, &y_linear, options.turn_lights ? &lights : nullptr);
  if (!options.turn_lights)
    for (const RelitImage& im : images)
      if (im.active) lights.push_back(im.light);
  // The test every stage shares (capture/encoding_test.h); without a verdict, linear.
  const LambertianTest test = RunLambertianTest(y_linear, lights);
  const bool srgb = test.conclusive && !test.verdict.IsLinear();
  w.encoding_report = std::string("input: ") + (srgb ? "sRGB, decoded to linear light" : "linear") + " (" +
                      test.Report() + "; --input to choose)";
  if (!srgb) return;
  w.input_used = "srgb";
  for (size_t i = 0; i < images.size(); ++i) {
    if (w.grey[i].empty()) continue;
    w.grey[i] = DecodeSrgbGrey(w.grey[i]);
    images[i].grey = w.grey[i];
  }
}

}  // namespace ptm::reg
