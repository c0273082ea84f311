// GL render throughput next to the CPU renderer's, frames per second at 4096 x 4096 for a
// PTM LRGB and an HSH-9 RGB model in the default mode (Google Benchmark).
//   gl:          one frame drawn into the float framebuffer, glFinish per frame;
//   gl_readback: the same plus glReadPixels into a reused cv::Mat (what `render --gpu` does);
//   cpu:         ptm::RenderModel into a reused buffer, all cores.
// Run: build/bin/gl_render_bench (--benchmark_filter=gl/ for the GL frames only). It renders
// through surfaceless EGL: on a machine with a GPU and its Mesa or vendor EGL driver it measures
// that GPU (check the "renderer" line it prints); here it measures llvmpipe.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>

#include "bench/bench_models.h"
#include "render/cpu_render.h"
#include "render/gl_renderer.h"

namespace {

using ptm::Basis;
using ptm::Factoring;

// One model (and its GL upload) at a time: a 4096^2 HSH-9 RGB model is 1.8 GB of floats.
struct Cache {
  Basis basis = Basis::kPtm;
  Factoring factoring = Factoring::kRgb;
  int size = 0;
  std::unique_ptr<ptm::Model> model;
  std::unique_ptr<ptm::GlRenderer> gl;
};
Cache g_cache;
std::unique_ptr<ptm::EglContext> g_context;

const ptm::Model& CachedModel(int size, Basis basis, Factoring factoring) {
  if (g_cache.model && g_cache.size == size && g_cache.basis == basis &&
      g_cache.factoring == factoring)
    return *g_cache.model;
  g_cache.gl.reset();
  g_cache.model = std::make_unique<ptm::Model>();
  ptm::Model& m = *g_cache.model;
  ptm::bench::FillRandomModel(size, basis, factoring, &m);
  g_cache.size = size, g_cache.basis = basis, g_cache.factoring = factoring;
  return m;
}

// Nullptr (and the benchmark skipped with the reason) when no EGL context can be made.
ptm::GlRenderer* CachedGl(benchmark::State& state, const ptm::Model& model) {
  try {
    if (!g_context) g_context = std::make_unique<ptm::EglContext>();
    if (!g_cache.gl) {
      g_cache.gl = std::make_unique<ptm::GlRenderer>(model);
      std::fprintf(stderr, "renderer: %s\n", g_cache.gl->Describe().c_str());
    }
  } catch (const ptm::Error& e) {
    state.SkipWithError(e.what());
    return nullptr;
  }
  return g_cache.gl.get();
}

ptm::RenderOptions NextLight(double* angle) {
  ptm::RenderOptions o;
  o.light_in_object = Eigen::Vector3d(0.5 * std::cos(*angle), 0.5 * std::sin(*angle), 0.7);
  *angle += 0.1;  // A new light each frame, as a viewer being dragged sees.
  return o;
}

void Counters(benchmark::State& state, int size) {
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["MPix/s"] = benchmark::Counter(
      static_cast<double>(size) * size * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}

void BM_Gl(benchmark::State& state, Basis basis, Factoring factoring, bool readback) {
  const int size = static_cast<int>(state.range(0));
  const ptm::Model& model = CachedModel(size, basis, factoring);
  ptm::GlRenderer* gl = CachedGl(state, model);
  if (gl == nullptr) return;
  double angle = 0;
  cv::Mat out;
  gl->Render(NextLight(&angle), &out);  // Warm-up: Mesa compiles shader variants lazily, and
  gl->Finish();                         // the first touch of fresh buffers costs page faults.
  for (auto _ : state) {
    if (readback) {
      gl->Render(NextLight(&angle), &out);
    } else {
      gl->RenderOffscreen(NextLight(&angle));
      gl->Finish();
    }
  }
  Counters(state, size);
}

// glReadPixels and the conversion to RenderModel's layout alone, for the last frame drawn.
void BM_GlReadbackOnly(benchmark::State& state, Basis basis, Factoring factoring) {
  const int size = static_cast<int>(state.range(0));
  ptm::GlRenderer* gl = CachedGl(state, CachedModel(size, basis, factoring));
  if (gl == nullptr) return;
  double angle = 0;
  cv::Mat out;
  gl->Render(NextLight(&angle), &out);
  gl->Finish();
  for (auto _ : state) gl->ReadBack(&out);
  Counters(state, size);
}

void BM_Cpu(benchmark::State& state, Basis basis, Factoring factoring) {
  const int size = static_cast<int>(state.range(0));
  const ptm::Model& model = CachedModel(size, basis, factoring);
  double angle = 0;
  cv::Mat out;                                       // Reused between frames.
  ptm::RenderModel(model, NextLight(&angle), &out);  // Warm-up: the output's first touch.
  for (auto _ : state) {
    ptm::RenderModel(model, NextLight(&angle), &out);
    benchmark::DoNotOptimize(out.data);
  }
  Counters(state, size);
}

constexpr int kSize = 4096;
constexpr double kMinSeconds = 3;  // Several frames each even at llvmpipe's pace.
// Registered with the same settings: one size, wall-clock time, a few seconds each.
template <class Fn, class... Args>
void Add(const std::string& name, Fn fn, Args... args) {
  benchmark::RegisterBenchmark(name.c_str(), fn, args...)
      ->Arg(kSize)
      ->UseRealTime()
      ->MinTime(kMinSeconds)
      ->Unit(benchmark::kMillisecond);
}

void RegisterAll() {
  for (auto [name, basis, factoring] : {std::tuple{"ptm_lrgb", Basis::kPtm, Factoring::kMalzbender},
                                        std::tuple{"hsh9_rgb", Basis::kHsh9, Factoring::kRgb}}) {
    const std::string n = name;
    Add("gl/" + n, BM_Gl, basis, factoring, false);
    Add("gl_readback/" + n, BM_Gl, basis, factoring, true);
    Add("readback_only/" + n, BM_GlReadbackOnly, basis, factoring);
    Add("cpu/" + n, BM_Cpu, basis, factoring);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  // GL objects go before their context, and the context before static destruction.
  g_cache.gl.reset();
  g_context.reset();
  benchmark::Shutdown();
  return 0;
}
