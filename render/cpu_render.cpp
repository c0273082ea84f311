#include "render/cpu_render.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/codecs/srgb.h"
#include "render/derived.h"

namespace ptm {

std::string RenderModeName(RenderMode mode) {
  switch (mode) {
    case RenderMode::kDefault: return "default";
    case RenderMode::kNormals: return "normals";
    case RenderMode::kDiffuseGain: return "diffuse-gain";
    case RenderMode::kSpecular: return "specular";
  }
  return "?";
}

bool ParseRenderMode(const std::string& name, RenderMode* mode) {
  for (RenderMode m : {RenderMode::kDefault, RenderMode::kNormals, RenderMode::kDiffuseGain, RenderMode::kSpecular})
    if (RenderModeName(m) == name) return *mode = m, true;
  return false;
}

cv::Mat RenderModel(const Model& model, const RenderOptions& options) {
  cv::Mat out;
  RenderModel(model, options, &out);
  return out;
}

void RenderModel(const Model& model, const RenderOptions& options, cv::Mat* out_mat) {
  const int out_channels = model.factoring == Factoring::kRgb ? model.channels : 3;
  // Derived modes always produce RGB (normals, gained or enhanced grey is still drawn as RGB).
  const bool derived = options.mode != RenderMode::kDefault;
  out_mat->create(model.height, model.width, CV_32FC(derived ? 3 : out_channels));
  cv::Mat& out = *out_mat;
  Eigen::Vector3d light = options.light_in_object.normalized();
  float w[kMaxLightWeights];  // Once per light: the same for every pixel.
  EvalLightWeights(model, light, w);
  if (options.threads > 0) cv::setNumThreads(options.threads);
  cv::parallel_for_(cv::Range(0, model.height), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      float* dst = out.ptr<float>(r);
      const size_t row_start = static_cast<size_t>(r) * model.width;
      if (options.mode == RenderMode::kDefault && model.learned) {
        EvalLearnedPixels(model, row_start, model.width, w, dst);
      } else if (options.mode == RenderMode::kDefault) {
        for (int c = 0; c < model.width; ++c) EvalPixel(model, row_start + c, w, dst + c * out_channels);
      } else {
        RenderDerivedRow(model, options, light, row_start, dst);
      }
      // An empty pixel (no photograph saw it) renders as nothing, whatever its coefficients.
      const int cn = derived ? 3 : out_channels;
      if (model.has_coverage)
        for (int c = 0; c < model.width; ++c)
          if (model.Empty(row_start + c)) std::fill_n(dst + c * cn, cn, 0.0f);
    }
  });
}

cv::Mat RenderToImage(const cv::Mat& render, const Model& model) {
  cv::Mat v = render.clone();
  cv::max(v, 0.0, v);
  cv::min(v, 1.0, v);
  if (model.linear_light) {
    // Every value of every channel (forEach<float> on a 3-channel image visits only the first
    // third of each row's values: the bug that made --linear renders dark).
    cv::Mat flat = v.reshape(1);
    const Encoding& e = model.encoding;
    flat.forEach<float>([&e](float& x, const int*) { x = e.ToCode(x); });
  }
  if (v.channels() == 3) cv::cvtColor(v, v, cv::COLOR_RGB2BGR);
  cv::Mat image;
  if (model.value_max == 255.0) v.convertTo(image, CV_8U, 255.0);
  else v.convertTo(image, CV_16U, 65535.0);
  // Empty pixels are transparent: an alpha channel, 0 there and full elsewhere.
  const cv::Mat coverage = model.has_coverage ? cv::Mat(model.height, model.width, CV_32F,
                                                        const_cast<float*>(model.coverage.data()))
                                              : cv::Mat();
  if (coverage.empty() || cv::countNonZero(coverage <= 0) == 0) return image;
  cv::Mat alpha(image.size(), image.depth(), cv::Scalar(model.value_max == 255.0 ? 255 : 65535));
  alpha.setTo(0, coverage <= 0);
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  if (planes.size() == 1) planes = {planes[0], planes[0], planes[0]};
  planes.push_back(alpha);
  cv::merge(planes, image);
  return image;
}

}  // namespace ptm
