#include "capture/encoding_test.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/srgb.h"

namespace ptm {
namespace {
constexpr double kMargin = 0.9;     // The better reading must explain the capture this much better.
constexpr double kDark = 0.15;      // Samples below this share of the pixel's brightest: shadow.
constexpr double kClipped = 0.98;   // Samples above this: clipped.
constexpr int kMinSamples = 6;      // Lit samples a pixel needs to be judged.
constexpr long kMinPixels = 50;     // Pixels the test needs for a verdict.

using Samples = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// How far the samples are from pure Lambertian shading, I = b . l per pixel with no offset:
// per pixel the least-squares b from its lit, unclipped samples and the RMS residual relative
// to their mean; the median over the pixels judged (their count in *judged).
double LambertianMismatch(const Samples& samples, const std::vector<Eigen::Vector3d>& lights, long* judged) {
  std::vector<double> relative;
  const long m = samples.cols();
  for (long q = 0; q < samples.rows(); ++q) {
    float brightest = 0;
    for (long k = 0; k < m; ++k) brightest = std::max(brightest, samples(q, k));
    if (brightest <= 0) continue;
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int used = 0;
    double sum = 0;
    auto lit = [&](double v) { return std::isfinite(v) && v >= kDark * brightest && v <= kClipped; };
    for (long k = 0; k < m; ++k) {
      const double v = samples(q, k);
      if (!lit(v)) continue;
      const Eigen::Vector3d& l = lights[static_cast<size_t>(k)];
      ata += l * l.transpose();
      atb += v * l;
      sum += v, ++used;
    }
    if (used < kMinSamples) continue;
    const Eigen::Vector3d b = ata.ldlt().solve(atb);
    double r2 = 0;
    for (long k = 0; k < m; ++k) {
      const double v = samples(q, k);
      if (!lit(v)) continue;
      const double e = v - b.dot(lights[static_cast<size_t>(k)]);
      r2 += e * e;
    }
    relative.push_back(std::sqrt(r2 / used) / (sum / used));
  }
  *judged = static_cast<long>(relative.size());
  if (relative.empty()) return 1;
  std::nth_element(relative.begin(), relative.begin() + static_cast<long>(relative.size() / 2), relative.end());
  return relative[relative.size() / 2];
}
}  // namespace

std::string LambertianTest::Report() const {
  char text[240];
  std::snprintf(text, sizeof(text), "Lambertian test: mismatch %.4f as linear, %.4f decoded from sRGB on %ld pixels: %s",
                mismatch_linear, mismatch_srgb, pixels,
                !conclusive ? "no verdict (within the margin, or too few lit matte pixels)"
                            : verdict.IsLinear() ? "linear" : "sRGB");
  return text;
}

LambertianTest RunLambertianTest(const Samples& samples, const std::vector<Eigen::Vector3d>& lights) {
  if (static_cast<size_t>(samples.cols()) != lights.size())
    throw InputError("the Lambertian test needs one light per image (" + std::to_string(samples.cols()) + " images, " +
                     std::to_string(lights.size()) + " lights)");
  LambertianTest test;
  Samples decoded = samples.unaryExpr([](float v) { return std::isfinite(v) ? SrgbToLinear(std::max(v, 0.0f)) : v; });
  long judged_linear = 0, judged_srgb = 0;
  test.mismatch_linear = LambertianMismatch(samples, lights, &judged_linear);
  test.mismatch_srgb = LambertianMismatch(decoded, lights, &judged_srgb);
  test.pixels = std::min(judged_linear, judged_srgb);
  const bool srgb = test.mismatch_srgb < kMargin * test.mismatch_linear;
  const bool linear = test.mismatch_linear < kMargin * test.mismatch_srgb;
  test.conclusive = test.pixels >= kMinPixels && (srgb || linear);
  test.verdict = srgb ? Encoding::Srgb() : Encoding::Linear();
  test.verdict.source = test.Report();
  return test;
}

LambertianTest RunLambertianTest(const std::vector<cv::Mat>& images, const std::vector<Eigen::Vector3d>& lights,
                                 const cv::Mat& valid) {
  if (images.empty()) throw InputError("the Lambertian test needs images");
  std::vector<cv::Mat> coarse;
  for (const cv::Mat& image : images) {
    if (image.size() != images[0].size()) throw InputError("the Lambertian test needs images of one size");
    coarse.push_back(CoarseGrey(image, kLambertianTestPx));
  }
  const cv::Size size = coarse[0].size();
  cv::Mat keep;
  if (!valid.empty()) cv::resize(valid, keep, size, 0, 0, cv::INTER_AREA);
  std::vector<int> pixels;  // Coarse pixels that every image saw whole.
  for (int p = 0; p < size.area(); ++p)
    if (keep.empty() || keep.at<uint8_t>(p / size.width, p % size.width) == 255) pixels.push_back(p);
  Samples samples(static_cast<long>(pixels.size()), static_cast<long>(images.size()));
  for (size_t i = 0; i < coarse.size(); ++i)
    for (size_t q = 0; q < pixels.size(); ++q)
      samples(static_cast<long>(q), static_cast<long>(i)) = coarse[i].at<float>(pixels[q] / size.width, pixels[q] % size.width);
  return RunLambertianTest(samples, lights);
}

}  // namespace ptm
