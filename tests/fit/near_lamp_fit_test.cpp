// Near lamps and flash power in the fit (fit/lamps.h, fit/power.h): the geometry, the tiles'
// direction bound, recovery of a model photographed under a near lamp with uneven power, and
// each power estimate against the powers the images were made with.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <random>

#include "capture/base/atomic_file.h"
#include "capture/codecs/image_io.h"
#include "capture/codecs/srgb.h"
#include "fit/fitter.h"
#include "fit/lamps.h"
#include "fit/power.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

constexpr double kDeg = std::numbers::pi / 180;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// Lamps at `distance` px along each light, powers lognormal with relative spread `sigma`.
FitLights NearLights(const std::vector<Eigen::Vector3d>& lights, double distance, double sigma, unsigned seed) {
  FitLights f;
  f.directions = lights;
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, sigma);
  for (const Eigen::Vector3d& l : lights) {
    if (distance > 0) f.positions.push_back(distance * l);
    if (sigma > 0) f.power.push_back(std::exp(gauss(rng)));
  }
  return f;
}

// The photographs of `model` under `lights`: each pixel at its own direction, times its
// irradiance, as the simulator makes them (float EXR, so nothing clips or rounds).
std::vector<fs::path> Photograph(const fs::path& dir, const Model& model, const FitLights& lights) {
  fs::create_directories(dir);
  std::vector<fs::path> paths;
  const cv::Size size(model.width, model.height);
  for (size_t i = 0; i < lights.size(); ++i) {
    cv::Mat image(model.height, model.width, CV_32FC3);
    for (int r = 0; r < model.height; ++r)
      for (int c = 0; c < model.width; ++c) {
        const LampSample lamp = SeeLamp(lights, i, c, r, size);
        float w[kMaxTerms], rgb[3];
        EvalBasis(model.basis, lamp.direction, w);
        EvalPixel(model, static_cast<size_t>(r) * model.width + c, w, rgb);
        image.at<cv::Vec3f>(r, c) = cv::Vec3f(rgb[2], rgb[1], rgb[0]) * static_cast<float>(lamp.irradiance);
      }
    paths.push_back(dir / ("img_" + std::to_string(100 + i) + ".exr"));
    WriteExrImage(paths.back(), image);
  }
  return paths;
}

// A model whose renders are positive (0.2 + small variations), as photographs are.
Model PositiveModel(int width, int height, Basis basis, unsigned seed) {
  Model m = test::RandomModel(width, height, basis, Factoring::kRgb, seed, -0.05f, 0.05f);
  const int terms = m.Terms();
  for (size_t p = 0; p < m.Pixels() * 3; ++p) m.coeffs[p * terms + (basis == Basis::kPtm ? 5 : 0)] += 0.6f;
  return m;
}

FitOptions Options(const std::string& basis) {
  FitOptions o;
  o.basis = basis;
  o.quiet = true;
  return o;
}

TEST(NearLamp, InverseIrradianceRowIsSeeLampsIrradiance) {
  const auto lights = NearLights(test::HemisphereLights(5), 300, 0.2, 1);
  const cv::Size size(60, 40);
  std::vector<float> row(size.width);
  for (size_t i = 0; i < lights.size(); ++i) {
    InverseIrradianceRow(lights, i, 7, 0, size.width, size, row.data());
    for (int x = 0; x < size.width; ++x)
      EXPECT_NEAR(row[x] * SeeLamp(lights, i, x, 7, size).irradiance, 1.0, 1e-6) << i << " " << x;
  }
  // At the centre point a lamp's irradiance is its power: the falloff is normalised there.
  FitLights centred = lights;
  const cv::Size odd(61, 41);
  for (size_t i = 0; i < lights.size(); ++i)
    EXPECT_NEAR(SeeLamp(centred, i, 30, 20, odd).irradiance, lights.power[i], 1e-12);
}

TEST(NearLamp, EveryPixelIsWithinTheTileBoundOfItsTilesDirection) {
  const auto lights = NearLights(test::HemisphereLights(12, 10, 80), 600, 0, 2);  // 3 widths of 200.
  const cv::Size size(200, 150);
  for (double tolerance : {0.25, 0.5, 2.0}) {
    const LightTiles tiles(lights, size, tolerance);
    EXPECT_LE(tiles.max_error_deg(), tolerance);
    double worst = 0;
    for (int y = 0; y < size.height; y += 3)
      for (int x = 0; x < size.width; x += 3) {
        const auto shared = tiles.DirectionsAt(x / tiles.tile_px(), y / tiles.tile_px());
        for (size_t i = 0; i < lights.size(); ++i)
          worst = std::max(worst, AngleDeg(shared[i], SeeLamp(lights, i, x, y, size).direction));
      }
    EXPECT_GT(tiles.tile_px(), 2);
    EXPECT_LE(worst, tiles.max_error_deg() + 1e-9) << "tolerance " << tolerance << ", tiles of " << tiles.tile_px();
  }
  // Distant lights: one tile, no error.
  FitLights distant;
  distant.directions = lights.directions;
  const LightTiles one(distant, size, 0.5);
  EXPECT_EQ(one.cols() * one.rows(), 1);
  EXPECT_EQ(one.max_error_deg(), 0);
}

// Under a lamp 1 image width away, with 20% power jitter given, the fit recovers the model:
// renders at distant held-out lights to within what the tiles' direction bound allows, where
// the fit that takes the lamps as distant and the power as 1 is far off.
TEST(NearLamp, AModelPhotographedUnderANearLampIsRecovered) {
  TempDir dir;
  const Model truth = PositiveModel(64, 48, Basis::kHsh9, 3);
  const FitLights lights = NearLights(test::HemisphereLights(30, 15, 80), 64, 0.2, 4);
  const auto images = Photograph(dir.path(), truth, lights);
  FitOptions o = Options("hsh9");
  o.tile_tolerance_deg = 0.05;
  Model fitted;
  const FitSummary s = FitModel(images, lights, o, &fitted);
  EXPECT_GT(s.tiles, 1);
  EXPECT_LE(s.tile_error_deg, 0.05);
  // A 0.05 degree direction error moves a render of these coefficients (|gradient| < 2 per
  // radian) by under 2e-3; float accumulation adds far less.
  const auto held_out = test::HemisphereLights(9, 25, 75);
  EXPECT_LT(test::MaxRenderDifference(truth, fitted, held_out), 2e-3);
  EXPECT_LT(s.residual_rms, 5e-4);

  FitLights distant;
  distant.directions = lights.directions;
  Model naive;
  FitModel(images, distant, o, &naive);
  EXPECT_GT(test::MaxRenderDifference(truth, naive, held_out), 0.05);
}

// The photographs of `model` (linear light) under `lights` as a camera writes them: sRGB code
// values in 16-bit PNGs (16 bits, so that rounding stays far below the tolerances below).
std::vector<fs::path> PhotographSrgb(const fs::path& dir, const Model& model, const FitLights& lights) {
  std::vector<fs::path> linear = Photograph(dir / "linear", model, lights), paths;
  fs::create_directories(dir / "srgb");
  for (const fs::path& p : linear) {
    cv::Mat image = ReadImage(p), encoded;
    cv::Mat flat = image.reshape(1);
    flat.forEach<float>([](float& v, const int*) { v = LinearToSrgb(std::clamp(v, 0.0f, 1.0f)); });
    image.convertTo(encoded, CV_16UC3, 65535.0);
    paths.push_back(dir / "srgb" / p.filename().replace_extension(".png"));
    WriteImageAtomic(paths.back(), encoded);
  }
  return paths;
}

// A near lamp and uneven power on sRGB photographs: the falloff and the powers divide light,
// not code values. Fitted in code values with the lamps and powers given, the model sees the
// code values a distant lamp of power 1 would have given (the same fit as of that capture, but
// for the tiles' direction error); dividing the code values instead, as the fit once did, is far
// off. Fitted in linear light, the model is the one photographed.
TEST(NearLamp, SrgbPhotographsAreDividedInLinearLight) {
  TempDir dir;
  const Model truth = PositiveModel(48, 36, Basis::kHsh9, 8);
  const FitLights near = NearLights(test::HemisphereLights(30, 15, 80), 96, 0.15, 9);
  FitLights distant;
  distant.directions = near.directions;
  const auto near_images = PhotographSrgb(dir.path() / "near", truth, near);
  const auto distant_images = PhotographSrgb(dir.path() / "distant", truth, distant);
  FitOptions o = Options("hsh9");
  o.tile_tolerance_deg = 0.05;
  o.encoding = Encoding::Srgb("stated");
  Model from_near, from_distant;
  FitModel(near_images, near, o, &from_near);
  FitModel(distant_images, distant, o, &from_distant);
  EXPECT_FALSE(from_near.linear_light);
  const auto held_out = test::HemisphereLights(9, 25, 75);
  // The two fits saw the same code values but for 0.05 degrees of direction (under 2e-3 of a
  // render, as above, times the sRGB curve's slope of at most 2.5 over these values) and 16-bit
  // rounding.
  EXPECT_LT(test::MaxRenderDifference(from_near, from_distant, held_out), 5e-3);
  // What dividing the code values does: the samples' space taken as light.
  FitOptions as_light = o;
  as_light.encoding = Encoding::Linear("wrong on purpose");
  Model wrong;
  FitModel(near_images, near, as_light, &wrong);
  EXPECT_GT(test::MaxRenderDifference(wrong, from_distant, held_out), 0.03);
  // In linear light the model photographed comes back (its renders, before encoding).
  o.fit_space = FitSpace::kLinear;
  Model linear;
  FitModel(near_images, near, o, &linear);
  EXPECT_TRUE(linear.linear_light);
  EXPECT_LT(test::MaxRenderDifference(truth, linear, held_out), 3e-3);
}

// Known powers of distant lamps on sRGB photographs: the same rule without tiles of lamps (the
// powers cannot be folded into the light matrix in code values).
TEST(FlashPower, KnownPowersDivideSrgbPhotographsInLinearLight) {
  TempDir dir;
  const Model truth = PositiveModel(40, 30, Basis::kHsh4, 10);
  const FitLights flash = NearLights(test::HemisphereLights(24, 15, 80), 0, 0.2, 11);
  FitLights steady;
  steady.directions = flash.directions;
  FitOptions o = Options("hsh4");
  o.encoding = Encoding::Srgb("stated");
  Model from_flash, from_steady;
  FitModel(PhotographSrgb(dir.path() / "flash", truth, flash), flash, o, &from_flash);
  FitModel(PhotographSrgb(dir.path() / "steady", truth, steady), steady, o, &from_steady);
  // 16-bit rounding of the same code values, a 1e-5 of full scale, and the table of ToFit.
  EXPECT_LT(test::MaxRenderDifference(from_flash, from_steady, test::HemisphereLights(9, 25, 75)), 1e-3);
}

// The object estimate tells the powers but for the part the basis spans (RemoveSmoothPart):
// on noise-free data that part is all it misses.
TEST(FlashPower, TheObjectTellsTheJitterTheBasisDoesNotSpan) {
  TempDir dir;
  const Model truth = PositiveModel(48, 36, Basis::kHsh4, 5);
  FitLights lights = NearLights(test::HemisphereLights(32, 15, 80), 0, 0.1, 6);
  const auto images = Photograph(dir.path(), truth, lights);
  FitOptions o = Options("hsh4");
  o.power.source = PowerSource::kObject;
  Model fitted;
  const FitSummary s = FitModel(images, FitLights{lights.directions, {}, {}, 0}, o, &fitted);
  ASSERT_EQ(s.power.size(), lights.size());
  std::vector<double> truth_rough = lights.power, estimate_rough = s.power;
  RemoveSmoothPart(Basis::kHsh4, lights.directions, &truth_rough);
  RemoveSmoothPart(Basis::kHsh4, lights.directions, &estimate_rough);
  double worst = 0;
  for (size_t i = 0; i < lights.size(); ++i)
    worst = std::max(worst, std::abs(std::log(estimate_rough[i] / truth_rough[i])));
  // Not exact even without noise: a power that varies with the direction as the basis does is
  // the same as a model that does only where a pixel's reflectance is flat in the light, so the
  // part removed leaks into the rest at second order (its ~3% times the model's ~10% change
  // over the lights: 0.3%). The jitter itself is 10%: an estimate that tells nothing is 30x off.
  EXPECT_LT(worst, 5e-3);
}

// A flat grey card under a near lamp with uneven power: the reference estimate recovers every
// power; an image whose card clips is told apart and filled, with a warning naming it.
TEST(FlashPower, AReferenceCardTellsEveryPowerAndAClippingOneIsNamed) {
  TempDir dir;
  const cv::Size size(64, 48);
  const FitLights lights = NearLights(test::HemisphereLights(24, 20, 80), 128, 0.1, 7);
  const cv::Rect card(8, 8, 20, 14);
  std::vector<fs::path> images;
  for (size_t i = 0; i < lights.size(); ++i) {
    cv::Mat image(size, CV_32FC3);
    for (int r = 0; r < size.height; ++r)
      for (int c = 0; c < size.width; ++c) {
        const LampSample lamp = SeeLamp(lights, i, c, r, size);
        const Eigen::Vector3d n = card.contains({c, r}) ? Eigen::Vector3d::UnitZ()
                                                         : Eigen::Vector3d(0.3 * std::sin(c * 0.3), 0.2, 1).normalized();
        const float albedo = card.contains({c, r}) ? (i == 5 ? 40.0f : 0.5f) : 0.3f + 0.002f * c;  // Image 5 clips.
        const float v = albedo * static_cast<float>(std::max(0.0, n.dot(lamp.direction)) * lamp.irradiance);
        image.at<cv::Vec3f>(r, c) = cv::Vec3f(v, v, v);
      }
    images.push_back(dir.path() / ("img_" + std::to_string(100 + i) + ".exr"));
    WriteExrImage(images.back(), image);
  }
  FitOptions o = Options("hsh9");
  o.power.source = PowerSource::kReference;
  o.power.reference = card;
  Model fitted;
  FitLights given = lights;
  given.power.clear();
  const FitSummary s = FitModel(images, given, o, &fitted);
  ASSERT_EQ(s.power_source, PowerSource::kReference);
  ASSERT_GE(s.power_estimates.size(), 2u);
  const PowerEstimate& reference = s.power_estimates[1];
  EXPECT_TRUE(std::isnan(reference.power[5]));
  EXPECT_FALSE(reference.notes[5].empty());
  bool named = false;
  for (const std::string& w : s.warnings) named |= w.find("img_105.exr") != std::string::npos;
  EXPECT_TRUE(named);
  // The others: exact but for float rounding, up to one gain (the card's albedo).
  double gain = 0;
  int known = 0;
  for (size_t i = 0; i < lights.size(); ++i)
    if (i != 5) gain += std::log(reference.power[i] / lights.power[i]), known += 1;
  gain /= known;
  for (size_t i = 0; i < lights.size(); ++i) {
    if (i == 5) continue;
    EXPECT_NEAR(std::log(reference.power[i] / lights.power[i]), gain, 1e-4) << i;
  }
}

TEST(FlashPower, FillFromKeepsTheGaugeOfWhatItFills) {
  PowerEstimate known, fallback;
  known.power = {1.0, 2.0, std::nan(""), 0.5};
  fallback.power = {2.0, 4.0, 3.0, 1.0};  // The same ratios at twice the gain.
  EXPECT_EQ(FillFrom(fallback, &known), 1);
  EXPECT_NEAR(known.power[2] / known.power[0], 1.5, 1e-12);
  EXPECT_NEAR(RmsLogDifference(known, fallback), 0, 1e-12);
}

// What `--power auto` applies: a spread that jitters from shot to shot beyond its uncertainty.
// A smooth trend with the light direction (what a glossy ball's lobe leaks into its diffuse
// part; here 4% per unit of l_x: in PTM's span, nearly in HSH's) is not jitter, however large against the
// uncertainty; a 3%
// jitter at a stated 1.5% is (chi-square about 4 per degree of freedom, the 99% bound 1.5).
TEST(FlashPower, OnlyJitterBeyondItsUncertaintyIsSpread) {
  const std::vector<Eigen::Vector3d> lights = test::HemisphereLights(40, 15, 75);
  PowerEstimate trend, jitter;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0, 1);
  for (const Eigen::Vector3d& l : lights) {
    trend.power.push_back(std::exp(0.04 * l.x()));
    jitter.power.push_back(std::exp(0.03 * gauss(rng)));
    trend.uncertainty.push_back(0.005), jitter.uncertainty.push_back(0.015);
  }
  for (Basis b : {Basis::kPtm, Basis::kHsh9}) {
    const PowerSpread smooth = SpreadOf(trend, b, lights), rough = SpreadOf(jitter, b, lights);
    EXPECT_EQ(smooth.dof, 40 - BasisTerms(b));
    EXPECT_LT(smooth.chi2, 0.05 * smooth.bound) << BasisName(b);  // Exactly 0 for PTM's span.
    EXPECT_GT(rough.chi2, rough.bound) << BasisName(b);
    // The 99% quantile of chi-square: for 34 degrees of freedom 56.06 (tables).
    if (b == Basis::kPtm) {
      EXPECT_NEAR(rough.bound, 56.06, 0.3);
    }
  }
  // Too few images to tell: no test (dof 0), so the estimate would be applied as it is.
  PowerEstimate few = jitter;
  few.power.resize(8), few.uncertainty.resize(8);
  EXPECT_EQ(SpreadOf(few, Basis::kPtm, std::vector<Eigen::Vector3d>(lights.begin(), lights.begin() + 8)).dof,
            0);
}

}  // namespace
}  // namespace ptm
