#include "fit/evaluate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "model/convert_sink.h"
#include "model/light_solve.h"
#include "fit/samples.h"

namespace ptm {

double ModelPsnr(const Model& model, const std::vector<std::filesystem::path>& images,
                 const std::vector<Eigen::Vector3d>& lights) {
  FitLights distant;
  distant.directions = lights;
  return ModelPsnr(model, images, distant);
}

namespace {
// Sums over every pixel and channel of the images of (render, photograph) pairs, the render at
// each pixel's own lamp, times `gain` and clamped as displayed when `displayed`.
// `visit(rendered, photographed, image index)`.
template <typename Visit>
void ForEachRendered(const Model& model, const std::vector<std::filesystem::path>& images,
                     const FitLights& lights, float gain, bool displayed, Visit visit,
                     const cv::Mat& region = cv::Mat()) {
  std::vector<float> row;
  const cv::Size size(model.width, model.height);
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat image = ReadImage(images[i]);
    if (image.cols != model.width || image.rows != model.height)
      throw InputError(images[i].string(), "size differs from the model");
    SampleDecoder decoder(image.depth());
    float w[kMaxLightWeights];
    EvalLightWeights(model, lights.directions[i], w);
    const bool uniform = lights.positions.empty() || !lights.positions[i];
    const Encoding& e = model.encoding;
    const bool proportional = model.linear_light || e.IsLinear();
    const float power = static_cast<float>(lights.Power(i));
    const int cn = image.channels();
    row.resize(static_cast<size_t>(image.cols) * cn);
    for (int r = 0; r < image.rows; ++r) {
      decoder.Row(image, r, row.data());
      for (int c = 0; c < image.cols; ++c) {
        if (model.Empty(static_cast<size_t>(r) * model.width + c)) continue;  // Nothing to compare.
        if (!region.empty() && !region.at<uint8_t>(r, c)) continue;
        float rgb[3];
        float irradiance = power;
        if (!uniform) {
          const LampSample lamp = SeeLamp(lights, i, c, r, size);
          EvalLightWeights(model, lamp.direction, w);
          irradiance = static_cast<float>(lamp.irradiance);
        }
        EvalPixel(model, static_cast<size_t>(r) * model.width + c, w, rgb);
        const float scale = irradiance * gain;
        for (int k = 0; k < std::min(cn, 3); ++k) {
          // The lamp's irradiance and the gain multiply light: a model of code values is
          // decoded for it (and encoded again), one of linear light is multiplied.
          float v = rgb[k];
          if (scale != 1.0f) v = proportional ? v * scale : e.ToCode(e.ToLinear(v) * scale);
          if (displayed) v = std::clamp(v, 0.0f, 1.0f);
          if (displayed && model.linear_light) v = model.encoding.ToCode(v);
          visit(v, std::clamp(row[static_cast<size_t>(c) * cn + k], 0.0f, 1.0f), i);
        }
      }
    }
  }
}

double Psnr(double sum, long count) {
  const double mse = count ? sum / count : 0;
  return mse > 0 ? 10 * std::log10(1.0 / mse) : 99.0;
}
}  // namespace

double ModelPsnrAfterGain(const Model& model, const std::vector<std::filesystem::path>& images,
                          const std::vector<Eigen::Vector3d>& lights, double* gain) {
  FitLights distant;
  distant.directions = lights;
  // The gain that fits the renders in linear light (an exposure multiplies light).
  const Encoding& e = model.encoding;
  double mm = 0, my = 0;
  ForEachRendered(model, images, distant, 1.0f, false, [&](float m, float y, size_t) {
    if (y >= 1.0f) return;  // A clipped photograph says only "at least".
    const double light = model.linear_light ? m : e.ToLinear(m);
    mm += light * light, my += light * e.ToLinear(y);
  });
  *gain = mm > 0 ? my / mm : 1.0;
  double sum = 0;
  long count = 0;
  ForEachRendered(model, images, distant, static_cast<float>(*gain), true, [&](float m, float y, size_t) {
    sum += (m - y) * static_cast<double>(m - y), ++count;
  });
  return Psnr(sum, count);
}

PsnrReport MeasurePsnr(const Model& model, const std::vector<std::filesystem::path>& images,
                       const FitLights& lights, const cv::Mat& region) {
  if (!region.empty() &&
      (region.cols != model.width || region.rows != model.height || region.type() != CV_8UC1))
    throw InputError("the region mask is not an 8-bit image of the model's size");
  std::vector<double> sum(images.size(), 0.0);
  std::vector<long> count(images.size(), 0);
  ForEachRendered(
      model, images, lights, 1.0f, true,
      [&](float m, float y, size_t i) {
        sum[i] += (m - y) * static_cast<double>(m - y), ++count[i];
      },
      region);
  PsnrReport report;
  double all = 0, mean = 0;
  long n = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    report.per_image_db.push_back(Psnr(sum[i], count[i]));
    all += sum[i], n += count[i], mean += report.per_image_db.back();
  }
  report.pooled_db = Psnr(all, n);
  report.mean_db = images.empty() ? 0 : mean / images.size();
  return report;
}

double ModelPsnr(const Model& model, const std::vector<std::filesystem::path>& images, const FitLights& lights) {
  return MeasurePsnr(model, images, lights).pooled_db;
}

HoldoutResult LeaveOutCheck(const std::vector<std::filesystem::path>& images,
                            const std::vector<Eigen::Vector3d>& lights, FitOptions options,
                            const std::string& kind, int k) {
  FitLights distant;
  distant.directions = lights;
  options.power.source = PowerSource::kNone;
  return LeaveOutCheck(images, distant, options, kind, k);
}

HoldoutResult LeaveOutCheck(const std::vector<std::filesystem::path>& images, const FitLights& lights,
                            FitOptions options, const std::string& kind, int k) {
  const int n = static_cast<int>(images.size());
  if (k <= 0 || k >= n) throw UsageError("--holdout must be between 1 and the number of images - 1");
  HoldoutResult result;
  std::vector<bool> out(n, false);
  for (int j = 0; j < k; ++j) {
    int i = static_cast<int>((j + 0.5) * n / k);
    out[std::min(i, n - 1)] = true;
  }
  std::vector<std::filesystem::path> fit_images, test_images;
  FitLights fit_lights, test_lights;
  fit_lights.surface_height_px = test_lights.surface_height_px = lights.surface_height_px;
  std::vector<std::filesystem::path> fit_masks;
  for (int i = 0; i < n; ++i) {
    FitLights& to = out[i] ? test_lights : fit_lights;
    (out[i] ? test_images : fit_images).push_back(images[i]);
    if (!out[i] && !options.valid_masks.empty()) fit_masks.push_back(options.valid_masks[i]);
    if (out[i]) result.held_out.push_back(i);
    to.directions.push_back(lights.directions[i]);
    if (!lights.positions.empty()) to.positions.push_back(lights.positions[i]);
    if (!lights.power.empty()) to.power.push_back(lights.power[i]);
  }
  options.basis = kind;
  options.valid_masks = fit_masks;
  options.quiet = true;
  options.power.source = PowerSource::kNone;  // The powers `lights` carries.
  Model model;
  FitModel(fit_images, fit_lights, options, &model);
  result.psnr_db = ModelPsnr(model, test_images, test_lights);
  return result;
}

Model ConvertToRgb(const Model& model, Basis basis, const std::vector<Eigen::Vector3d>& lights) {
  const RgbConversion conversion(model, basis, lights);
  Model out = conversion.rgb_shape();
  out.Allocate();
  const size_t w = model.width;
  cv::parallel_for_(cv::Range(0, model.height), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r)
      conversion.ConvertRow(model.CoeffsAt(r, 0), model.chroma.empty() ? nullptr : model.chroma.data() + r * w * 3,
                            out.CoeffsAt(r, 0));
  });
  return out;
}

}  // namespace ptm
