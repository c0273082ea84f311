#include "fit/evaluate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "fit/convert_sink.h"
#include "fit/light_solve.h"
#include "fit/samples.h"

namespace ptm {

double ModelPsnr(const Model& model, const std::vector<std::filesystem::path>& images,
                 const std::vector<Eigen::Vector3d>& lights) {
  double sum = 0;
  long count = 0;
  std::vector<float> row;
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat image = ReadImage(images[i]);
    if (image.cols != model.width || image.rows != model.height)
      throw InputError(images[i].string(), "size differs from the model");
    SampleDecoder decoder(image.depth(), false);
    float w[kMaxTerms];
    EvalBasis(model.basis, lights[i], w);
    const int cn = image.channels();
    row.resize(static_cast<size_t>(image.cols) * cn);
    for (int r = 0; r < image.rows; ++r) {
      decoder.Row(image, r, row.data());
      for (int c = 0; c < image.cols; ++c) {
        float rgb[3];
        EvalPixel(model, static_cast<size_t>(r) * model.width + c, w, rgb);
        for (int k = 0; k < std::min(cn, 3); ++k) {
          float v = std::clamp(rgb[k], 0.0f, 1.0f);
          if (model.linear_light) v = LinearToSrgb(v);
          const double e = v - std::clamp(row[static_cast<size_t>(c) * cn + k], 0.0f, 1.0f);
          sum += e * e;
          ++count;
        }
      }
    }
  }
  const double mse = count ? sum / count : 0;
  return mse > 0 ? 10 * std::log10(1.0 / mse) : 99.0;
}

HoldoutResult LeaveOutCheck(const std::vector<std::filesystem::path>& images,
                            const std::vector<Eigen::Vector3d>& lights, FitOptions options, Basis basis, int k) {
  const int n = static_cast<int>(images.size());
  if (k <= 0 || k >= n) throw UsageError("--holdout must be between 1 and the number of images - 1");
  HoldoutResult result;
  std::vector<bool> out(n, false);
  for (int j = 0; j < k; ++j) {
    int i = static_cast<int>((j + 0.5) * n / k);
    out[std::min(i, n - 1)] = true;
  }
  std::vector<std::filesystem::path> fit_images, test_images;
  std::vector<Eigen::Vector3d> fit_lights, test_lights;
  for (int i = 0; i < n; ++i) {
    if (out[i]) result.held_out.push_back(i), test_images.push_back(images[i]), test_lights.push_back(lights[i]);
    else fit_images.push_back(images[i]), fit_lights.push_back(lights[i]);
  }
  options.basis = BasisName(basis);
  options.quiet = true;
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
