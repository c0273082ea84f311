// Lights stage throughput, Google Benchmark. Targets (issue 4): highlight finding at most
// 30 ms per 2048x2048 image (decoding excluded, reported beside it), and the joint Ceres
// refinement of 100 images of a radius-30 sphere under 1 s. Run: build/bin/lights_bench
// (bench/lights_accuracy.sh runs the accuracy side).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "lights/detect.h"
#include "lights/highlight.h"
#include "lights/image_stack.h"
#include "lights/outline.h"
#include "lights/refine.h"
#include "lights/synthetic.h"

namespace {
using namespace ptm::lights;

constexpr int kBig = 2048;
const Eigen::Vector3d kBigSphere(1500, 400, 30);

std::vector<Eigen::Vector3d> Spiral(int count) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < count; ++i) {
    const double z = std::sin((15 + 60.0 * (i + 0.5) / count) * std::numbers::pi / 180);
    const double az = i * 137.50776405 * std::numbers::pi / 180, r = std::sqrt(1 - z * z);
    v.emplace_back(r * std::cos(az), r * std::sin(az), z);
  }
  return v;
}

SyntheticScene BigScene() {
  SyntheticScene s;
  s.width = s.height = kBig;
  s.spheres = {SyntheticSphere{kBigSphere.head<2>(), kBigSphere.z()}};
  return s;
}

// Two 2048x2048 8-bit photographs of the scene: [0] is measured, [1] stands in for the median.
const std::vector<cv::Mat>& BigImages() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> v;
    for (const Eigen::Vector3d& d :
         {Eigen::Vector3d(0.3, 0.4, 0.8), Eigen::Vector3d(-0.5, 0.1, 0.8)})
      v.push_back(
          QuantiseTo8Bit(RenderSynthetic(BigScene(), {SyntheticLight{d, std::nullopt, 1}})));
    return v;
  }();
  return images;
}

cv::Rect CropOf(const Eigen::Vector3d& g) {
  const int half = static_cast<int>(std::ceil(g.z() + std::max(8.0, 0.35 * g.z())));
  return {static_cast<int>(g.x()) - half, static_cast<int>(g.y()) - half, 2 * half + 1,
          2 * half + 1};
}

// Per image with the sphere known (a hint, or after detection): the grey crop and the
// closed-form highlight, which is all the per-image work of the main pass.
void BM_HighlightPerImage2048(benchmark::State& state) {
  const cv::Mat& image = BigImages()[0];
  const cv::Rect crop = CropOf(kBigSphere);
  const cv::Mat median = GreyCrop(BigImages()[1], crop);
  for (auto _ : state) {
    const cv::Mat grey = GreyCrop(image, crop);
    HighlightObservation obs =
        FindHighlight(grey, median, crop.tl(), kBigSphere, HighlightOptions{});
    benchmark::DoNotOptimize(obs);
  }
}
BENCHMARK(BM_HighlightPerImage2048)->Unit(benchmark::kMillisecond);

// Per image without hints: the downsampled grey copy the detection pass keeps (its Hough
// transform and scoring then run once per capture, on up to 64 such copies).
void BM_DetectionCopyPerImage2048(benchmark::State& state) {
  const cv::Mat& image = BigImages()[0];
  const double scale = DetectScale(image.size(), 12);
  for (auto _ : state) {
    cv::Mat small = GreyDownsampled(image, scale);
    benchmark::DoNotOptimize(small.data);
  }
  state.counters["scale"] = scale;
}
BENCHMARK(BM_DetectionCopyPerImage2048)->Unit(benchmark::kMillisecond);

// For comparison: decoding one 2048x2048 8-bit PNG (what reading an image costs anyway).
void BM_DecodePng2048(benchmark::State& state) {
  std::vector<uint8_t> png;
  cv::imencode(".png", BigImages()[0], png);
  for (auto _ : state) {
    cv::Mat m = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    benchmark::DoNotOptimize(m.data);
  }
}
BENCHMARK(BM_DecodePng2048)->Unit(benchmark::kMillisecond);

// The joint refinement (both solves and the covariance) of N images of a radius-30 sphere.
struct RefineFixture {
  std::vector<cv::Mat> greys;
  RefineProblem problem;
};

RefineFixture MakeRefineFixture(int n) {
  SyntheticScene scene;
  scene.width = 120, scene.height = 90;
  scene.spheres = {SyntheticSphere{{60, 45}, 30}};
  const cv::Rect crop = CropOf({60, 45, 30}) & cv::Rect(0, 0, 120, 90);
  RefineFixture f;
  for (const Eigen::Vector3d& d : Spiral(n))
    f.greys.push_back(GreyCrop(
        QuantiseTo8Bit(RenderSynthetic(scene, {SyntheticLight{d, std::nullopt, 1}})), crop));
  const cv::Mat median = MedianImage(f.greys), maximum = MaxImage(f.greys);
  OutlineOptions oo;
  oo.search_px = 7.5;
  const OutlineFit outline =
      FitOutline({{median, crop.tl(), "median"}, {maximum, crop.tl(), "max"}}, {60, 45, 30}, oo);
  RefineProblem& p = f.problem;
  p.geom = outline.geom;
  p.saturation = SaturationLevel(CV_8U);
  p.pixel_sigma_floor = std::sqrt(1.0 / 12) / 255;
  HighlightOptions ho;
  ho.saturation = p.saturation;
  for (const cv::Mat& g : f.greys) {
    const HighlightObservation h = FindHighlight(g, median, crop.tl(), outline.geom, ho);
    if (!h.found) continue;
    RefineImage im;
    im.grey = &g;
    im.offset = crop.tl();
    im.centroid_px = h.best.centroid_px;
    im.blob_radius_px = h.best.radius_px;
    im.light = MirrorDirection(p.camera, outline.geom, h.best.centroid_px);
    im.peak = h.best.peak, im.background = h.background, im.saturated = h.best.saturated > 0;
    p.images.push_back(im);
  }
  return f;
}

void BM_JointRefinement(benchmark::State& state) {
  const RefineFixture f = MakeRefineFixture(static_cast<int>(state.range(0)));
  RefineOptions o;
  o.threads = 2;
  o.supersample = static_cast<int>(state.range(1));
  double solve = 0, covariance = 0;
  for (auto _ : state) {
    const RefineResult r = RefineSphere(f.problem, o);
    solve += r.seconds_solve, covariance += r.seconds_covariance;
    state.counters["residuals"] = r.residuals;
  }
  state.counters["solve_ms"] = 1000 * solve / static_cast<double>(state.iterations());
  state.counters["covariance_ms"] = 1000 * covariance / static_cast<double>(state.iterations());
}
// Args: images, sub-samples per pixel side (3 is the default).
BENCHMARK(BM_JointRefinement)
    ->Args({40, 3})
    ->Args({100, 3})
    ->Args({100, 2})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
