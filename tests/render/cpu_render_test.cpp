// The CPU reference renderer: the default mode is the model's own evaluation, the derived
// modes follow formats.md's closed forms.
#include "render/cpu_render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "capture/codecs/srgb.h"
#include "render/derived.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

// Float arithmetic in a different order (threads, vectorisation): a few float ulps of O(1).
constexpr float kFloatTolerance = 1e-5f;

TEST(CpuRender, DefaultModeIsTheModelsEvaluationTopRowFirst) {
  for (Factoring f : {Factoring::kRgb, Factoring::kMalzbender, Factoring::kPlane}) {
    const Model m = test::RandomModel(13, 7, Basis::kHsh9, f, 4);
    RenderOptions o;
    o.light_in_object = Eigen::Vector3d(-0.3, 0.5, 0.8);
    cv::Mat img = RenderModel(m, o);
    ASSERT_EQ(img.rows, 7);
    ASSERT_EQ(img.cols, 13);
    float w[kMaxTerms];
    EvalBasis(m.basis, o.light_in_object.normalized(), w);
    for (int r = 0; r < m.height; ++r)
      for (int c = 0; c < m.width; ++c) {
        float rgb[3];
        EvalPixel(m, static_cast<size_t>(r) * m.width + c, w, rgb);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(img.at<cv::Vec3f>(r, c)[k], rgb[k], kFloatTolerance);
      }
  }
}

// A Lambertian pixel's luminance fitted by a PTM peaks at its normal.
TEST(Derived, NormalOfAPeakedPtmIsItsMaximum) {
  const float lu = 0.3f, lv = -0.2f;
  // L = -(u - lu)^2 - (v - lv)^2 + 1 = -u^2 - v^2 + 2 lu u + 2 lv v + const.
  const float a[6] = {-1, -1, 0, 2 * lu, 2 * lv, 0.5f};
  Eigen::Vector3f n = NormalFromPtm(a);
  EXPECT_NEAR(n.x(), lu, 1e-6);
  EXPECT_NEAR(n.y(), lv, 1e-6);
  EXPECT_NEAR(n.norm(), 1.0f, 1e-6);
  // A saddle has no interior maximum: the normal lies on the rim.
  const float saddle[6] = {1, -1, 0, 0.1f, 0, 0};
  EXPECT_NEAR(NormalFromPtm(saddle).z(), 0.0f, 1e-6);
}

TEST(Derived, DiffuseGainOfOneIsTheIdentityAndKeepsTheValueAtTheNormal) {
  const float a[6] = {-0.4f, -0.3f, 0.1f, 0.2f, -0.1f, 0.7f};
  float out[6];
  DiffuseGain(a, 0.1f, -0.2f, 1.0f, out);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(out[k], a[k], 1e-7);
  // For any gain, L'(n) = L(n): diffuse gain steepens the lobe about the normal.
  DiffuseGain(a, 0.1f, -0.2f, 3.0f, out);
  auto eval = [](const float* c, float u, float v) { return c[0] * u * u + c[1] * v * v + c[2] * u * v + c[3] * u + c[4] * v + c[5]; };
  EXPECT_NEAR(eval(out, 0.1f, -0.2f), eval(a, 0.1f, -0.2f), 1e-6);
}

TEST(Derived, ALightIndependentHshModelFacesTheCamera) {
  // Constant luminance has no preferred light: the normal is (0,0,1), drawn as (0.5,0.5,1).
  Model m = test::RandomModel(2, 2, Basis::kHsh4, Factoring::kRgb, 1, 0, 0);
  for (size_t p = 0; p < m.Pixels(); ++p)
    for (int c = 0; c < 3; ++c) m.coeffs[p * 12 + c * 4 + 0] = 1.0f;  // Constant only.
  RenderOptions o;
  o.mode = RenderMode::kNormals;
  cv::Mat img = RenderModel(m, o);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      cv::Vec3f v = img.at<cv::Vec3f>(r, c);
      EXPECT_NEAR(v[0], 0.5f, 1e-5);
      EXPECT_NEAR(v[1], 0.5f, 1e-5);
      EXPECT_NEAR(v[2], 1.0f, 1e-5);
    }
}

TEST(CpuRender, OutputImageIsClampedAndInThePhotosDepth) {
  Model m = test::RandomModel(3, 2, Basis::kPtm, Factoring::kRgb, 2, -3, 3);
  RenderOptions o;
  cv::Mat img = RenderToImage(RenderModel(m, o), m);
  EXPECT_EQ(img.depth(), CV_8U);
  m.value_max = 65535;
  EXPECT_EQ(RenderToImage(RenderModel(m, o), m).depth(), CV_16U);
}

// A model in linear light is written re-encoded to sRGB, every channel of every pixel (the
// written image was once encoded in the first third of each row's values only).
TEST(CpuRender, LinearModelsAreWrittenAsSrgbInEveryChannel) {
  Model m = test::RandomModel(17, 5, Basis::kPtm, Factoring::kRgb, 3, 0, 0.5f);
  m.linear_light = true;
  RenderOptions o;
  const cv::Mat render = RenderModel(m, o);
  const cv::Mat img = RenderToImage(render, m);
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c)
      for (int k = 0; k < 3; ++k) {
        const float linear = std::clamp(render.at<cv::Vec3f>(r, c)[k], 0.0f, 1.0f);
        // RGB render, BGR image; half a level of rounding.
        EXPECT_NEAR(img.at<cv::Vec3b>(r, c)[2 - k], LinearToSrgb(linear) * 255, 0.5 + 1e-3) << r << "," << c << "," << k;
      }
}

}  // namespace
}  // namespace ptm
