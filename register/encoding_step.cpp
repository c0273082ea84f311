// `--input auto` (steps.h): whether the photographs' values are linear light or sRGB-encoded,
// decided by the data. The relit model is Lambertian-like, in linear light, and registration
// in the wrong one is 3 to 10 times less accurate (docs/register.md). A matte surface is
// Lambertian in linear light only, so both readings are sampled on a coarse copy with the
// transforms found so far, each pixel fitted with pure Lambertian shading (no offset, which
// would hide part of a gamma curve), and the reading with the smaller median residual is kept.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "register/prepare.h"
#include "register/relit.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kCoarsePx = 128;        // Longer side of the copies compared.
constexpr double kPreferSrgb = 0.9;   // sRGB must explain the capture this much better.
constexpr double kDark = 0.15;        // Samples below this share of the pixel's brightest: shadow.
constexpr double kClipped = 0.98;     // Samples above this: clipped.
constexpr int kMinSamples = 6;        // Lit samples a pixel needs to be judged.

// How far the images are from pure Lambertian shading, I = b . l per pixel with no offset
// (which a gamma curve cannot hide, as the relit model's offset term partly does): per pixel
// the least-squares b from its lit, unclipped samples and the RMS residual relative to their
// mean; the median over the pixels. `samples` p x m, `lights` m in the object frame.
double LambertianMismatch(const SampleMatrix& samples, const std::vector<Eigen::Vector3d>& lights) {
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
    for (long k = 0; k < m; ++k) {
      const double v = samples(q, k);
      if (v < kDark * brightest || v > kClipped) continue;
      ata += lights[static_cast<size_t>(k)] * lights[static_cast<size_t>(k)].transpose();
      atb += v * lights[static_cast<size_t>(k)];
      sum += v, ++used;
    }
    if (used < kMinSamples) continue;
    const Eigen::Vector3d b = ata.ldlt().solve(atb);
    double r2 = 0;
    for (long k = 0; k < m; ++k) {
      const double v = samples(q, k);
      if (v < kDark * brightest || v > kClipped) continue;
      const double e = v - b.dot(lights[static_cast<size_t>(k)]);
      r2 += e * e;
    }
    relative.push_back(std::sqrt(r2 / used) / (sum / used));
  }
  if (relative.empty()) return 1;
  std::nth_element(relative.begin(), relative.begin() + static_cast<long>(relative.size() / 2), relative.end());
  return relative[relative.size() / 2];
}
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
  std::vector<RelitImage> linear = images, decoded = images;
  cv::Mat mask = w.mask;
  for (int k = 0; k < down; ++k) cv::pyrDown(mask, mask);
  mask = mask > 127;
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat g = images[i].grey;
    for (int k = 0; k < down; ++k) cv::pyrDown(g, g);
    linear[i].grey = g;
    decoded[i].grey = DecodeSrgbGrey(g);
    linear[i].reference_from_image = decoded[i].reference_from_image =
        PyramidTransform(images[i].reference_from_image, f);
  }
  SampleMatrix y_linear, y_srgb;
  std::vector<Eigen::Vector3d> lights;
  SampleCommon(linear, mask, &y_linear, options.turn_lights ? &lights : nullptr);
  SampleCommon(decoded, mask, &y_srgb, nullptr);
  if (!options.turn_lights)
    for (const RelitImage& im : images)
      if (im.active) lights.push_back(im.light);
  const double m_linear = LambertianMismatch(y_linear, lights), m_srgb = LambertianMismatch(y_srgb, lights);
  const bool srgb = m_srgb < kPreferSrgb * m_linear;
  char text[200];
  std::snprintf(text, sizeof(text),
                "input: %s (Lambertian mismatch %.4f as linear, %.4f decoded from sRGB; --input to choose)",
                srgb ? "sRGB, decoded to linear light" : "linear", m_linear, m_srgb);
  w.encoding_report = text;
  if (!srgb) return;
  w.input_used = "srgb";
  for (size_t i = 0; i < images.size(); ++i) {
    if (w.grey[i].empty()) continue;
    w.grey[i] = DecodeSrgbGrey(w.grey[i]);
    images[i].grey = w.grey[i];
  }
}

}  // namespace ptm::reg
