// Validity masks in the fit (fit/masked_pixel.h): samples no camera saw are left out of the
// fit, the basis choice and the residuals; a pixel that cannot carry the basis gets a lower
// order of it or is left empty, and the model records its coverage, which renders as empty.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "capture/codecs/image_io.h"
#include "fit/fitter.h"
#include "fit/masked_pixel.h"
#include "model/model_io.h"
#include "render/cpu_render.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

// A pixel's light matrix and samples of a known HSH-9 response, some images invalid and
// their samples garbage: the lone fit recovers the response from the rest (to float rounding
// of O(1) values), lowers the order when too few remain, and leaves it empty below 3.
TEST(MaskedPixel, RecoversFromTheSamplesItHasAndLowersTheOrderWhenItMust) {
  const std::vector<Eigen::Vector3d> lights = test::HemisphereLights(30, 15, 80);
  const int n = static_cast<int>(lights.size()), terms = 9;
  std::vector<float> design(static_cast<size_t>(n) * terms);
  for (int i = 0; i < n; ++i) {
    float w[kMaxTerms];
    EvalBasis(Basis::kHsh9, lights[i], w);
    std::copy_n(w, terms, design.data() + i * terms);
  }
  const float truth[9] = {0.6f, 0.1f, -0.05f, 0.2f, 0.02f, -0.03f, 0.01f, 0.04f, -0.02f};
  std::vector<float> samples(static_cast<size_t>(n));
  std::vector<uint8_t> valid(n, 1);
  for (int i = 0; i < n; ++i) {
    float v = 0;
    for (int k = 0; k < terms; ++k) v += truth[k] * design[i * terms + k];
    samples[i] = v;
    if (i % 3 == 0) samples[i] = 5.0f, valid[i] = 0;  // Garbage a mask leaves out.
  }
  FitOptions o;
  o.censor_clipped = false;
  const MaskedPixelFit fit(Basis::kHsh9, n, o);
  float coeffs[kMaxTerms], chroma[3];
  MaskedPixel p =
      fit.Fit(samples.data(), 1, valid.data(), design.data(), nullptr, false, coeffs, chroma);
  EXPECT_EQ(p.valid, 20);
  EXPECT_EQ(p.terms, 9);
  for (int k = 0; k < terms; ++k) EXPECT_NEAR(coeffs[k], truth[k], 1e-4) << k;
  // Seven valid samples cannot carry nine terms: HSH-4 (the first four), the rest zero.
  std::fill(valid.begin(), valid.end(), 0);
  for (int i = 1; i <= 7; ++i) valid[i * 4] = 1;
  p = fit.Fit(samples.data(), 1, valid.data(), design.data(), nullptr, false, coeffs, chroma);
  EXPECT_EQ(p.valid, 7);
  EXPECT_EQ(p.terms, 4);
  for (int k = 4; k < terms; ++k) EXPECT_EQ(coeffs[k], 0.0f);
  // Two: empty.
  std::fill(valid.begin(), valid.end(), 0);
  valid[1] = valid[2] = 1;
  p = fit.Fit(samples.data(), 1, valid.data(), design.data(), nullptr, false, coeffs, chroma);
  EXPECT_EQ(p.terms, 0);
  for (int k = 0; k < terms; ++k) EXPECT_EQ(coeffs[k], 0.0f);
}

// A whole fit: images of a known model, each with a block of garbage that its validity mask
// leaves out, and one corner no image saw. Every covered pixel renders as the model does (a
// fit that ignored the masks is far off, and chooses its basis from the garbage); the corner
// is empty and renders transparent; the coverage survives the native file.
TEST(MaskedFit, MaskedSamplesAreLeftOutAndUnseenPixelsAreEmpty) {
  test::TempDir dir;
  const Model truth = test::RandomModel(48, 36, Basis::kHsh9, Factoring::kRgb, 12, -0.05f, 0.05f);
  Model shifted = truth;
  for (size_t p = 0; p < shifted.Pixels() * 3; ++p)
    shifted.coeffs[p * 9] += 0.5f;  // Positive renders.
  const std::vector<Eigen::Vector3d> lights = test::HemisphereLights(30, 15, 80);
  const std::vector<fs::path> clean = test::WriteModelImages(dir / "clean", shifted, lights);
  std::vector<fs::path> images;
  FitOptions o;
  o.quiet = true;
  fs::create_directories(dir / "masked");
  for (size_t i = 0; i < lights.size(); ++i) {
    cv::Mat image = ReadImage(clean[i]), mask(36, 48, CV_8U, cv::Scalar(255));
    const cv::Rect block(static_cast<int>(i * 7) % 40, static_cast<int>(i * 5) % 28, 8, 8);
    mask(block).setTo(0);
    mask(cv::Rect(0, 0, 3, 3)).setTo(0);  // No image sees this corner.
    image.setTo(cv::Scalar::all(3.0), mask == 0);
    images.push_back(dir / "masked" / clean[i].filename());
    WriteExrImage(images.back(), image);
    o.valid_masks.push_back(dir / "masked" / (clean[i].stem().string() + "_mask.png"));
    cv::imwrite(o.valid_masks.back().string(), mask);
  }
  Model fitted;
  const FitSummary s = FitModel(images, lights, o, &fitted);
  EXPECT_EQ(s.basis, Basis::kHsh9);  // Cross-validated on the pixels every image saw.
  EXPECT_EQ(s.pixels_empty, 9);
  EXPECT_GT(s.pixels_masked, 9);
  ASSERT_TRUE(fitted.has_coverage);
  const std::vector<Eigen::Vector3d> held_out = test::HemisphereLights(9, 25, 75);
  double worst = 0;
  for (const Eigen::Vector3d& l : held_out) {
    float wa[kMaxTerms], wb[kMaxTerms];
    EvalBasis(shifted.basis, l, wa);
    EvalBasis(fitted.basis, l, wb);
    for (size_t p = 0; p < fitted.Pixels(); ++p) {
      if (fitted.Empty(p)) continue;
      float a[3], b[3];
      EvalPixel(shifted, p, wa, a);
      EvalPixel(fitted, p, wb, b);
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, static_cast<double>(std::abs(a[c] - b[c])));
    }
  }
  // Float EXR photographs of the model itself: what is left is float rounding of O(1) sums.
  EXPECT_LT(worst, 1e-3);
  EXPECT_TRUE(fitted.Empty(0));
  EXPECT_FALSE(fitted.Empty(fitted.Pixels() - 1));
  // What the masks prevent.
  FitOptions blind = o;
  blind.valid_masks.clear();
  Model naive;
  FitModel(images, lights, blind, &naive);
  EXPECT_GT(test::MaxRenderDifference(shifted, naive, held_out), 0.1);
  // The coverage in the native file, and empty pixels transparent in a render.
  WriteModel(dir / "m.exr", fitted, ModelWriteOptions{});
  const Model back = ReadModel(dir / "m.exr");
  ASSERT_TRUE(back.has_coverage);
  EXPECT_EQ(back.coverage[0], 0.0f);
  EXPECT_FLOAT_EQ(back.coverage[fitted.Pixels() - 1], 1.0f);
  RenderOptions r;
  const cv::Mat image = RenderToImage(RenderModel(back, r), back);
  ASSERT_EQ(image.channels(), 4);
  EXPECT_EQ(image.at<cv::Vec4b>(0, 0)[3], 0);
  EXPECT_EQ(image.at<cv::Vec4b>(35, 47)[3], 255);
}

}  // namespace
}  // namespace ptm
