// CPU render throughput (megapixels per second) for each model kind, Google Benchmark.
// Target (issue 2, and issue 22 for a 27-plane learned model): at least 100 MP/s on 2 cores. Run: build/bin/render_bench
#include <benchmark/benchmark.h>

#include "bench/bench_models.h"
#include "render/cpu_render.h"

namespace {

// Frames of `model` with a new light each (on a circle), into a reused buffer as a viewer does.
void RenderFrames(benchmark::State& state, const ptm::Model& model, ptm::RenderMode mode) {
  ptm::RenderOptions options;
  options.mode = mode;
  double angle = 0;
  cv::Mat out;
  for (auto _ : state) {
    options.light_in_object = Eigen::Vector3d(0.5 * std::cos(angle), 0.5 * std::sin(angle), 0.7);
    angle += 0.1;
    ptm::RenderModel(model, options, &out);
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["MPix/s"] = benchmark::Counter(static_cast<double>(model.Pixels()) * state.iterations() / 1e6,
                                                benchmark::Counter::kIsRate);
}

void BM_Render(benchmark::State& state, ptm::Basis basis, ptm::Factoring factoring, ptm::RenderMode mode) {
  ptm::Model model;
  ptm::bench::FillRandomModel(static_cast<int>(state.range(0)), basis, factoring, &model);
  RenderFrames(state, model, mode);
}

void BM_RenderLearned(benchmark::State& state, ptm::RenderMode mode) {
  const int size = static_cast<int>(state.range(0)), planes = static_cast<int>(state.range(1));
  ptm::Model model;
  ptm::bench::FillRandomLearnedModel(size, size, planes, &model);
  RenderFrames(state, model, mode);
}

using ptm::Basis;
using ptm::Factoring;
using ptm::RenderMode;
BENCHMARK_CAPTURE(BM_Render, ptm_lrgb, Basis::kPtm, Factoring::kMalzbender, RenderMode::kDefault)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, ptm_rgb, Basis::kPtm, Factoring::kRgb, RenderMode::kDefault)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, hsh9_rgb, Basis::kHsh9, Factoring::kRgb, RenderMode::kDefault)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, hsh16_rgb, Basis::kHsh16, Factoring::kRgb, RenderMode::kDefault)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, hsh16_plane, Basis::kHsh16, Factoring::kPlane, RenderMode::kDefault)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, ptm_lrgb_specular, Basis::kPtm, Factoring::kMalzbender, RenderMode::kSpecular)->Arg(2048)->UseRealTime()->Unit(benchmark::kMillisecond);
// The learned kind at its default 27 planes (target, issue 22: at least 100 MP/s on 2 cores)
// and at 18 (relight's default). (Its derived modes go through its luminance PTM, as a
// polynomial model's do: see ptm_lrgb_specular.)
BENCHMARK_CAPTURE(BM_RenderLearned, rbf, RenderMode::kDefault)->Args({2048, 27})->Args({2048, 18})->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
