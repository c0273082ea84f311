// The per-pixel fit: exact recovery of noise-free data, every factoring, basis selection and
// the hard cases (too few lights, one ring of lights, non-finite and extreme input).
#include "fit/fitter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "capture/base/error.h"
#include "model/factoring.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
using test::TempDir;

// Noise-free float data is fitted in float arithmetic: 1e-5 is the bound and leaves
// two orders of magnitude above float rounding of ~30-term dot products of O(1) values.
constexpr double kRecoveryTolerance = 1e-5;

FitOptions Options(const std::string& basis, Factoring f = Factoring::kRgb) {
  FitOptions o;
  o.basis = basis;
  o.factoring = f;
  o.quiet = true;
  return o;
}

class NoiseFreeRecovery : public ::testing::TestWithParam<Basis> {};

TEST_P(NoiseFreeRecovery, PerChannelDataIsRecoveredTo1e5) {
  TempDir dir;
  const Basis basis = GetParam();
  const Model truth = test::RandomModel(17, 11, basis, Factoring::kRgb, 7);
  const auto lights = test::HemisphereLights(40);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  Model fitted;
  FitSummary s = FitModel(images, lights, Options(BasisName(basis)), &fitted);
  ASSERT_EQ(fitted.coeffs.size(), truth.coeffs.size());
  // Well conditioned (40 lights over the hemisphere), so coefficients themselves are checked.
  double worst = 0;
  for (size_t i = 0; i < truth.coeffs.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(fitted.coeffs[i] - truth.coeffs[i])));
  EXPECT_LT(worst, kRecoveryTolerance) << "condition " << s.solve.condition;
  EXPECT_LT(s.residual_max, kRecoveryTolerance);
  // And renders at lights that were not in the fit.
  EXPECT_LT(test::MaxRenderDifference(truth, fitted, test::HemisphereLights(13, 20, 80)), kRecoveryTolerance);
}

INSTANTIATE_TEST_SUITE_P(AllBases, NoiseFreeRecovery,
                         ::testing::Values(Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16),
                         [](const auto& info) { return BasisName(info.param); });

// Data each factoring represents exactly: chroma fixed per pixel, luminance a polynomial.
class FactoringReconstruction : public ::testing::TestWithParam<Factoring> {};

TEST_P(FactoringReconstruction, ReconstructsItsOwnSamples) {
  TempDir dir;
  const Factoring f = GetParam();
  Model truth = test::RandomModel(9, 7, Basis::kPtm, f, 3, -0.1f, 0.1f);
  for (size_t p = 0; p < truth.Pixels(); ++p) {
    float* a = truth.coeffs.data() + p * 6;
    float* chroma = truth.chroma.data() + p * 3;
    if (f == Factoring::kPlane) {
      a[5] = (p % 3 == 0) ? 0.4f : -0.4f;  // Pixels on both sides of the plane.
      const float s = chroma[0] + chroma[1] + chroma[2];
      for (int c = 0; c < 3; ++c) chroma[c] *= 1.5f / s;
    } else {
      a[5] += 0.6f;  // Positive luminance.
    }
  }
  const auto lights = test::HemisphereLights(30);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  for (bool refit : {false, true}) {
    FitOptions o = Options("ptm", f);
    o.refit = refit;
    Model fitted;
    FitSummary s = FitModel(images, lights, o, &fitted);
    // Plane data whose luminance crosses 0 at some lights has per-image chroma exactly P, so
    // the average is exact too: every factoring must reproduce its samples.
    EXPECT_LT(s.residual_max, 1e-4) << FactoringName(f) << " refit " << refit;
    EXPECT_LT(test::MaxRenderDifference(truth, fitted, lights), 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(AllFactorings, FactoringReconstruction,
                         ::testing::Values(Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane),
                         [](const auto& info) { return FactoringName(info.param); });

TEST(Factoring, PlaneLuminanceRunsFromMinusOneAtBlackToOneAtWhite) {
  float lum, chroma[3];
  const float black[3] = {1e-4f, 1e-4f, 1e-4f}, grey[3] = {0.5f, 0.5f, 0.5f}, white[3] = {0.9999f, 0.9999f, 0.9999f};
  FactorColour(Factoring::kPlane, black, &lum, chroma);
  EXPECT_NEAR(lum, -1.0f, 1e-3);
  FactorColour(Factoring::kPlane, grey, &lum, chroma);
  EXPECT_NEAR(lum, 0.0f, 1e-6);
  FactorColour(Factoring::kPlane, white, &lum, chroma);
  EXPECT_NEAR(lum, 1.0f, 1e-3);
  // A saturated orange on the light side reconstructs exactly from its own factors.
  const float orange[3] = {1.0f, 0.8f, 0.3f};
  ASSERT_TRUE(FactorColour(Factoring::kPlane, orange, &lum, chroma));
  EXPECT_NEAR(chroma[0] + chroma[1] + chroma[2], 1.5f, 1e-5);
  float back[3];
  ReconstructColour(Factoring::kPlane, chroma, lum, back);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(back[c], orange[c], 1e-5);
  EXPECT_NEAR(RefitLuminance(Factoring::kPlane, orange, chroma), lum, 1e-5);
}

TEST(BasisSelection, CrossValidationPicksTheBasisThatGeneratedTheData) {
  TempDir dir;
  const Model truth = test::RandomModel(20, 20, Basis::kPtm, Factoring::kRgb, 11);
  const auto lights = test::HemisphereLights(40);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  Model fitted;
  FitSummary s = FitModel(images, lights, Options("auto"), &fitted);
  EXPECT_EQ(s.basis, Basis::kPtm);
  ASSERT_EQ(s.scores.size(), 4u);
  for (const BasisScore& b : s.scores) EXPECT_TRUE(b.eligible) << BasisName(b.basis);
}

TEST(BasisSelection, TooFewLightsForABasisIsAClearError) {
  TempDir dir;
  const auto lights = test::HemisphereLights(5);
  const Model truth = test::RandomModel(4, 4, Basis::kHsh4, Factoring::kRgb, 1);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  Model fitted;
  try {
    FitModel(images, lights, Options("ptm"), &fitted);
    FAIL() << "6-term basis fitted with 5 lights";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fewer than the 6 terms"), std::string::npos) << e.what();
  }
}

TEST(BasisSelection, AutomaticSelectionFallsBackToASmallerBasisWithFewLights) {
  TempDir dir;
  const auto lights = test::HemisphereLights(8);  // ptm needs 6 + 3 for selection; hsh4 7.
  const Model truth = test::RandomModel(6, 6, Basis::kHsh4, Factoring::kRgb, 2);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  Model fitted;
  FitSummary s = FitModel(images, lights, Options("auto"), &fitted);
  EXPECT_EQ(s.basis, Basis::kHsh4);
  for (const BasisScore& b : s.scores) {
    if (b.basis != Basis::kHsh4) {
      EXPECT_FALSE(b.eligible) << BasisName(b.basis);
    }
  }
}

TEST(HardCases, OneElevationRingIsRegularisedWithAWarningNamingTheCondition) {
  TempDir dir;
  const auto lights = test::RingLights(24, 40);  // lu^2 + lv^2 is constant: rank-deficient PTM.
  const Model truth = test::RandomModel(8, 6, Basis::kPtm, Factoring::kRgb, 5);
  const auto images = test::WriteModelImages(dir.path(), truth, lights);
  Model fitted;
  FitSummary s = FitModel(images, lights, Options("ptm"), &fitted);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings[0].find("condition number"), std::string::npos) << s.warnings[0];
  for (float v : fitted.coeffs) ASSERT_TRUE(std::isfinite(v));
  // Ill-conditioned, so judged by re-rendered intensities, not coefficients: the ring's own
  // lights are reproduced (the lost direction is invisible to them). 1e-3 allows the bias
  // lambda = s_max / max_condition introduces.
  EXPECT_LT(test::MaxRenderDifference(truth, fitted, lights), 1e-3);

  FitOptions strict = Options("ptm");
  strict.solve.fail_if_ill_conditioned = true;
  EXPECT_THROW(FitModel(images, lights, strict, &fitted), NumericalError);
}

TEST(HardCases, NonFiniteExrSamplesGiveAFiniteModel) {
  TempDir dir;
  const auto lights = test::HemisphereLights(20);
  const auto images = test::WriteImages(dir.path(), 6, 5, lights, [](int r, int c, const Eigen::Vector3d& l, float* rgb) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const float v = static_cast<float>(l.z());
    rgb[0] = (r == 1 && c == 1) ? nan : v;
    rgb[1] = (r == 2 && c == 3) ? inf : v;
    rgb[2] = (r == 0 && c == 0) ? -inf : v;
  });
  for (Factoring f : {Factoring::kRgb, Factoring::kMalzbender, Factoring::kPlane}) {
    Model fitted;
    FitSummary s = FitModel(images, lights, Options("auto", f), &fitted);
    EXPECT_EQ(s.nonfinite_samples, 3 * 20);
    for (float v : fitted.coeffs) ASSERT_TRUE(std::isfinite(v)) << FactoringName(f);
    for (float v : fitted.chroma) ASSERT_TRUE(std::isfinite(v)) << FactoringName(f);
  }
}

TEST(HardCases, BlackAndSaturatedPixelsGiveAFiniteModel) {
  TempDir dir;
  const auto lights = test::HemisphereLights(20);
  const auto images = test::WriteImages(dir.path(), 4, 4, lights, [](int r, int, const Eigen::Vector3d& l, float* rgb) {
    const float v = r == 0 ? 0.0f : r == 1 ? 1.0f : static_cast<float>(l.z());
    rgb[0] = rgb[1] = rgb[2] = v;
  }, ".png");
  for (Factoring f : {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane}) {
    Model fitted;
    FitModel(images, lights, Options("ptm", f), &fitted);
    for (float v : fitted.coeffs) ASSERT_TRUE(std::isfinite(v)) << FactoringName(f);
    for (float v : fitted.chroma) ASSERT_TRUE(std::isfinite(v)) << FactoringName(f);
    float w[kMaxTerms], rgb[3];
    EvalBasis(Basis::kPtm, lights[3], w);
    EvalPixel(fitted, 0, w, rgb);  // Black row stays black.
    EXPECT_NEAR(rgb[0], 0.0f, 1e-3) << FactoringName(f);
    EvalPixel(fitted, 4, w, rgb);  // Saturated row stays white.
    EXPECT_NEAR(rgb[0], 1.0f, 1e-3) << FactoringName(f);
  }
}

TEST(BadInput, ImagesOfDifferentSizesNameTheImage) {
  TempDir dir;
  const auto lights = test::HemisphereLights(8);
  auto flat = [](int, int, const Eigen::Vector3d&, float* rgb) { rgb[0] = rgb[1] = rgb[2] = 0.5f; };
  auto images = test::WriteImages(dir / "a", 4, 4, {lights.begin(), lights.begin() + 7}, flat);
  images.push_back(test::WriteImages(dir / "b", 5, 4, {lights[7]}, flat)[0]);
  Model fitted;
  try {
    FitModel(images, lights, Options("hsh4"), &fitted);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(images.back().string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ptm

namespace ptm {
namespace {

// A surface whose true response exceeds full scale at some lights is photographed clipped.
// Treating the clipped samples as censored ("at least 1") must recover the true polynomial
// far better than fitting the clipped values themselves.
TEST(Censoring, ClippedSamplesAreFittedAsAtLeastFullScale) {
  test::TempDir dir;
  Model truth = test::RandomModel(6, 5, Basis::kPtm, Factoring::kRgb, 21, -0.2f, 0.2f);
  for (size_t p = 0; p < truth.Pixels(); ++p)
    for (int c = 0; c < 3; ++c) truth.coeffs[p * 18 + c * 6 + 5] = 0.75f + 0.05f * c;  // Bright.
  const auto lights = test::HemisphereLights(40);
  const auto images = test::WriteImages(dir.path(), truth.width, truth.height, lights,
                                        [&](int r, int c, const Eigen::Vector3d& l, float* rgb) {
                                          float w[kMaxTerms];
                                          EvalBasis(Basis::kPtm, l, w);
                                          EvalPixel(truth, static_cast<size_t>(r) * truth.width + c, w, rgb);
                                          for (int k = 0; k < 3; ++k) rgb[k] = std::min(rgb[k], 1.0f);
                                        }, ".png");
  FitOptions on = Options("ptm"), off = Options("ptm");
  off.censor_clipped = false;
  on.censor_iterations = 20;
  Model censored, plain;
  FitModel(images, lights, on, &censored);
  FitModel(images, lights, off, &plain);
  const auto test_lights = test::HemisphereLights(17, 20, 80);
  const double censored_error = test::MaxRenderDifference(truth, censored, test_lights);
  const double plain_error = test::MaxRenderDifference(truth, plain, test_lights);
  // 8-bit rounding of the photos limits either fit to about a level; censoring must at least
  // halve the error that treating clipped values as measurements leaves.
  EXPECT_LT(censored_error, 0.5 * plain_error) << censored_error * 255 << " vs " << plain_error * 255 << " levels";
}

}  // namespace
}  // namespace ptm
