// The blurred-disc rim model (lights/rim_model.h) on synthetic discs whose every pixel is
// integrated exactly enough: its circle against the truth.
#include "lights/rim_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "lights/rim_cells.h"

namespace ptm::lights {
namespace {

// A disc of radius r at (cx, cy), `inside` on `outside`, through a Gaussian lens blur of
// `sigma` px, each pixel the mean over its square (16 x 16 samples a pixel, the blur applied
// at that resolution, then the samples averaged).
cv::Mat BlurredDisc(cv::Size size, double cx, double cy, double r, double sigma, float inside,
                    float outside) {
  constexpr int kSuper = 16;
  cv::Mat fine(size.height * kSuper, size.width * kSuper, CV_32F);
  for (int y = 0; y < fine.rows; ++y)
    for (int x = 0; x < fine.cols; ++x) {
      // Pixel (c, r) covers [c - 0.5, c + 0.5]: sample k of it sits at c - 0.5 + (k + 0.5)/S.
      const double px = (x + 0.5) / kSuper - 0.5, py = (y + 0.5) / kSuper - 0.5;
      fine.at<float>(y, x) = std::hypot(px - cx, py - cy) < r ? inside : outside;
    }
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), sigma * kSuper);
  cv::Mat out;
  cv::resize(fine, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

// The rim model on four 80 x 80 images of that disc (0.2 to 0.8 on 0.05; the noise floor 8-bit
// quantisation's), from a start 0.4, 0.3 and 0.3 px off.
RimModelFit FitDiscs(double cx, double cy, double r, double sigma) {
  std::vector<cv::Mat> images;
  for (float inside : {0.2f, 0.5f, 0.8f, 0.35f})
    images.push_back(BlurredDisc(cv::Size(80, 80), cx, cy, r, sigma, inside, 0.05f));
  std::vector<const cv::Mat*> ptrs;
  for (const cv::Mat& m : images) ptrs.push_back(&m);
  RimModelOptions o;
  o.noise_floor = 1.0 / 255 / std::sqrt(12.0);
  return FitRimModel(ptrs, {0, 0}, CameraModel{}, Eigen::Vector3d(cx + 0.4, cy - 0.3, r + 0.3), o);
}

// A small ball behind a 1 px blur: the blurred edge of a disc lies inside the blurred edge of a
// straight line through the same rim point by s^2 / 2r (0.036 px at r = 15, s = 1.04 px, the
// lens' 1 px and the pixel's box), which the model must take into account. Without the term
// the radius came out 0.036 px small (14.9638), with it 15.0001 (14.9997 with the pixel's
// footprint, below); the tolerance, 0.01 px, is under a third of the term and above what is
// left (the blur's tails cut by the 80 px image).
TEST(RimModel, ABlurredSmallDiscKeepsItsRadius) {
  constexpr double kCx = 40.3, kCy = 39.6, kR = 15, kSigma = 1.0, kTolerancePx = 0.01;
  const RimModelFit fit = FitDiscs(kCx, kCy, kR, kSigma);
  ASSERT_TRUE(fit.converged);
  EXPECT_NEAR(fit.blur_px, kSigma, 0.1);
  EXPECT_NEAR(fit.geom.z(), kR, kTolerancePx);
  EXPECT_NEAR(fit.geom.x(), kCx, kTolerancePx);
  EXPECT_NEAR(fit.geom.y(), kCy, kTolerancePx);
}

// The pixel's footprint: the unit square seen along the edge's normal, under a Gaussian lens.
// PixelStep against the step averaged over the square by the midpoint rule (400 x 400 points:
// its error is under 1e-6 for a lens of 0.2 px and more), at normals from an axis to the
// diagonal, on both sides of the edge. A Gaussian of the square's variance (the model before)
// misses it by 0.021 at worst here (the sharpest lens).
TEST(RimModel, ThePixelsFootprintIsTheSquareSeenAlongTheNormal) {
  constexpr int kPoints = 400;
  constexpr double kTolerance = 1e-5;
  double worst_gaussian = 0;
  for (double sigma : {0.2, 0.5, 1.0}) {
    for (double angle_deg : {0.0, 1.0, 20.0, 45.0, 70.0, 90.0}) {
      const double nx = std::cos(angle_deg * M_PI / 180), ny = std::sin(angle_deg * M_PI / 180);
      for (double x : {-1.3, -0.45, 0.0, 0.2, 0.6, 1.1}) {
        double sum = 0;
        for (int i = 0; i < kPoints; ++i)
          for (int j = 0; j < kPoints; ++j) {
            const double tx = (j + 0.5) / kPoints - 0.5, ty = (i + 0.5) / kPoints - 0.5;
            sum += 0.5 * std::erfc(-(x - (tx * nx + ty * ny)) / (sigma * M_SQRT2));
          }
        const double exact = sum / (kPoints * kPoints);
        EXPECT_NEAR(rim::PixelStep(x, sigma, nx, ny), exact, kTolerance)
            << "sigma " << sigma << ", normal at " << angle_deg << " deg, x " << x;
        const double s = std::sqrt(sigma * sigma + rim::kPixelVariance);
        worst_gaussian =
            std::max(worst_gaussian, std::abs(0.5 * std::erfc(-x / (s * M_SQRT2)) - exact));
      }
    }
  }
  EXPECT_GT(worst_gaussian, 100 * kTolerance);  // What the footprint is for.
}

// A sharp ball (a 0.1 px lens) centred on a pixel: every arc's rim falls on the pixel grid at
// the same phases, so a footprint modelled wrong errs alike all round (the simulator's sphere,
// seed 8 of bench/lights_seeds.sh: its circle 5 deviations off). Measured: radius 0.0003 px
// small, the lens 0.095 px; with the square taken as a Gaussian of its variance, 0.0028 px
// large and 0.169 px (the square's corners read as blur). Tolerances: a third of that radius
// error, and a fifth of the lens.
TEST(RimModel, ASharpDiscOnThePixelGridKeepsItsRadius) {
  constexpr double kCx = 40, kCy = 40, kR = 15, kLens = 0.1, kTolerancePx = 0.001;
  const RimModelFit fit = FitDiscs(kCx, kCy, kR, kLens);
  ASSERT_TRUE(fit.converged);
  EXPECT_NEAR(fit.blur_px, kLens, 0.2 * kLens);
  EXPECT_NEAR(fit.geom.z(), kR, kTolerancePx);
  EXPECT_NEAR(fit.geom.x(), kCx, kTolerancePx);
  EXPECT_NEAR(fit.geom.y(), kCy, kTolerancePx);
}

}  // namespace
}  // namespace ptm::lights
