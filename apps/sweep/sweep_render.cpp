// Render: the CPU renderer (all threads, one thread) against the GL renderer (EGL offscreen,
// with and without reading the frame back), for float models and the same models as 8-bit
// files (.ptm, .rti) read back. Error: mean absolute difference, in 8-bit levels, from a
// double-precision evaluation of the float model (model/model.h's formulas), both clamped to
// 0..1 as displayed. The relief's fitted models are tiled to a larger frame so a frame's time
// is the evaluation, not the call.
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>

#include "apps/sweep/scenes.h"
#include "capture/base/atomic_file.h"
#include "capture/manifest.h"
#include "fit/fitter.h"
#include "model/model_io.h"
#include "render/cpu_render.h"
#include "render/gl_renderer.h"

namespace ptm::bench {
namespace {
namespace fs = std::filesystem;

struct RenderModelKind {
  std::string name;          // "hsh16 rgb".
  std::string basis;
  Factoring factoring = Factoring::kRgb;
  std::string ext;           // The 8-bit file: .ptm or .rti.
  PtmFormat ptm_format = PtmFormat::kRgb;
};

std::vector<RenderModelKind> ModelKinds(const BenchOptions& o) {
  std::vector<RenderModelKind> k = {{"ptm rgb", "ptm", Factoring::kRgb, ".ptm", PtmFormat::kRgb}};
  if (o.tiny) return k;
  if (!o.quick) k.push_back({"hsh9 rgb", "hsh9", Factoring::kRgb, ".rti", PtmFormat::kRgb});
  k.push_back({"hsh16 rgb", "hsh16", Factoring::kRgb, ".rti", PtmFormat::kRgb});
  if (!o.quick) k.push_back({"ptm malzbender", "ptm", Factoring::kMalzbender, ".ptm", PtmFormat::kLrgb});
  return k;
}

// `m` repeated nx x ny times.
Model Tile(const Model& m, int nx, int ny) {
  Model t = m;
  t.width = m.width * nx;
  t.height = m.height * ny;
  t.Allocate();
  const size_t fpp = m.FloatsPerPixel(), row = fpp * m.width, crow = 3 * size_t(m.width);
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < nx; ++x) {
      const size_t src = size_t(y % m.height) * m.width, dst = size_t(y) * t.width + size_t(x) * m.width;
      std::memcpy(t.coeffs.data() + dst * fpp, m.coeffs.data() + src * fpp, row * sizeof(float));
      if (!m.chroma.empty())
        std::memcpy(t.chroma.data() + dst * 3, m.chroma.data() + src * 3, crow * sizeof(float));
    }
  return t;
}

// The model in double precision at `light`, clamped to 0..1: CV_64FC3, RGB.
cv::Mat ReferenceRender(const Model& m, const Eigen::Vector3d& light) {
  double w[kMaxTerms];
  EvalBasis(m.basis, light.normalized(), w);
  const int terms = m.Terms();
  cv::Mat out(m.height, m.width, CV_64FC3);
  cv::parallel_for_(cv::Range(0, m.height), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r)
      for (int c = 0; c < m.width; ++c) {
        const float* a = m.CoeffsAt(r, c);
        auto dot = [&](int plane) {
          double s = 0;
          for (int k = 0; k < terms; ++k) s += double(a[plane * terms + k]) * w[k];
          return s;
        };
        cv::Vec3d& v = out.at<cv::Vec3d>(r, c);
        const float* p = m.chroma.empty() ? nullptr : m.chroma.data() + (size_t(r) * m.width + c) * 3;
        const double l = p ? dot(0) : 0;
        for (int ch = 0; ch < 3; ++ch) {
          double x = m.factoring == Factoring::kRgb ? dot(ch)
                     : m.factoring == Factoring::kPlane ? p[ch] + l * (l < 0 ? p[ch] : 1 - p[ch])
                                                        : p[ch] * l;
          v[ch] = std::clamp(x, 0.0, 1.0);
        }
      }
  });
  return out;
}

// Sum over pixels and channels of |clamp(render) - reference|.
double AbsDiffSum(const cv::Mat& render, const cv::Mat& reference) {
  double sum = 0;
  for (int r = 0; r < render.rows; ++r) {
    const float* a = render.ptr<float>(r);
    const double* b = reference.ptr<double>(r);
    for (int i = 0; i < render.cols * 3; ++i) sum += std::abs(std::clamp(double(a[i]), 0.0, 1.0) - b[i]);
  }
  return sum;
}

using RenderFn = std::function<void(const Eigen::Vector3d& light, cv::Mat* out)>;

struct Frames {
  const std::vector<Eigen::Vector3d>* lights;
  const std::vector<cv::Mat>* references;  // One per light, of the float model.
  std::string scene, time_unit;
};

// Renders every light once for the error (which also warms buffers and caches), then times
// `timed` (default: `render`) over all lights per repeat; seconds per frame.
void Measure(const BenchOptions& o, const Frames& f, const std::string& setting, const RenderFn& render,
             const std::function<void()>& timed, StageResult* result) {
  cv::Mat out;
  double sum = 0;
  for (size_t i = 0; i < f.lights->size(); ++i) {
    render((*f.lights)[i], &out);
    sum += AbsDiffSum(out, (*f.references)[i]);
  }
  BenchRow row;
  row.stage = "render";
  row.scene = f.scene;
  row.setting = setting;
  row.error = 255 * sum / (double(out.total()) * 3 * f.lights->size());
  row.error_unit = "levels MAD";
  const double n = double(f.lights->size());
  row.seconds = MedianSeconds(o.Repeats(), timed ? timed : [&] {
    for (const Eigen::Vector3d& l : *f.lights) render(l, &out);
  }) / n;
  row.time_unit = f.time_unit;
  row.repeats = o.Repeats();
  row.detail = Fixed(out.total() / 1e6 / row.seconds, 1) + " MP/s";
  AddRow(o, result, std::move(row));
}

RenderFn Cpu(const Model& m, int threads) {
  return [&m, threads](const Eigen::Vector3d& light, cv::Mat* out) {
    RenderOptions r;
    r.light_in_object = light;
    r.threads = threads;
    RenderModel(m, r, out);
  };
}

// The CPU rows of one model kind: all threads, one thread, the 8-bit file.
void SweepCpu(const BenchOptions& o, const Frames& f, const std::string& name, const Model& model, const Model& eight,
              const std::string& file_name, StageResult* result) {
  const int saved_threads = cv::getNumThreads();  // RenderOptions::threads sets OpenCV's count for good.
  const std::string threads = std::to_string(o.threads > 0 ? o.threads : saved_threads);
  Measure(o, f, name + " float, CPU " + threads + " threads", Cpu(model, o.threads), nullptr, result);
  if (!o.tiny) {
    Measure(o, f, name + " float, CPU 1 thread", Cpu(model, 1), nullptr, result);
    cv::setNumThreads(saved_threads);
  }
  Measure(o, f, name + " " + file_name + " 8-bit, CPU " + threads + " threads", Cpu(eight, o.threads), nullptr, result);
  cv::setNumThreads(saved_threads);
}

// The GL rows of one model kind; false (and a note) when GL is unavailable.
bool SweepGl(const BenchOptions& o, const Frames& f, const std::string& name, const Model& model, const Model& eight,
             const std::string& file_name, StageResult* result) {
  try {
    for (const Model* m : {&model, &eight}) {
      GlOffscreenRenderer gl(*m);
      if (result->notes.empty()) result->notes.push_back("GL: " + gl.Describe());
      const std::string what = name + (m == &model ? " float" : " " + file_name + " 8-bit");
      const RenderFn render = [&gl](const Eigen::Vector3d& light, cv::Mat* out) {
        RenderOptions r;
        r.light_in_object = light;
        gl.Render(r, out);
      };
      Measure(o, f, what + ", GL with readback", render, nullptr, result);
      if (m != &model || o.tiny || o.quick) continue;
      Measure(o, f, what + ", GL draw only (no readback)", render, [&] {
        for (const Eigen::Vector3d& l : *f.lights) {
          RenderOptions r;
          r.light_in_object = l;
          gl.renderer().RenderOffscreen(r);
        }
        gl.renderer().Finish();
      }, result);
    }
  } catch (const GlError& e) {
    result->notes.push_back(std::string("GL rows skipped (EGL/GL unavailable): ") + e.what());
    Say(o, result->notes.back());
    return false;
  }
  return true;
}

}  // namespace

StageResult SweepRender(const BenchOptions& o) {
  StageResult result;
  const SimScene scene = o.tiny ? PrepareScene(o, "relief", "relief_tiny", TinyPatch(20, 4)) : PrepareScene(o, "relief", "relief");
  const int tiles = o.tiny ? 1 : o.quick ? 2 : 3;
  const Capture capture = ReadCapture(scene.capture);
  std::vector<fs::path> images;
  for (const CaptureImage& im : capture.images) images.push_back(im.path);
  const std::vector<Eigen::Vector3d> fit_lights = capture.LightsInObject(scene.capture.string());
  std::vector<Eigen::Vector3d> lights = ReadHeldout(scene).lights;
  lights.resize(std::min<size_t>(lights.size(), 8));
  const int width = scene.width * tiles, height = scene.height * tiles;
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const fs::path models = o.out_dir / "models" / "render";
  EnsureDirectory(models);
  bool gl_ok = true;
  for (const RenderModelKind& kind : ModelKinds(o)) {
    FitOptions fit;
    fit.basis = kind.basis;
    fit.factoring = kind.factoring;
    fit.threads = o.threads;
    fit.quiet = true;
    Model fitted;
    FitModel(images, fit_lights, fit, &fitted);
    const Model model = Tile(fitted, tiles, tiles);
    const fs::path file = models / ((kind.basis + "-" + FactoringName(kind.factoring)) + kind.ext);
    WriteModel(file, model, ModelWriteOptions{kind.ptm_format, {}});
    const Model eight = ReadModel(file);
    std::vector<cv::Mat> references;
    for (const Eigen::Vector3d& l : lights) references.push_back(ReferenceRender(model, l));
    const Frames f{&lights, &references, scene.name + " " + size,
                   "per frame " + size + " (" + Fixed(width * height / 1e6, 2) + " MP)"};
    const std::string file_name = kind.ext == ".ptm" ? (kind.ptm_format == PtmFormat::kLrgb ? ".ptm LRGB" : ".ptm RGB") : kind.ext;
    SweepCpu(o, f, kind.name, model, eight, file_name, &result);
    if (gl_ok) gl_ok = SweepGl(o, f, kind.name, model, eight, file_name, &result);
  }
  result.description =
      "Models: the relief (samples/relief.json) fitted per basis, tiled " + std::to_string(tiles) + "x" +
      std::to_string(tiles) + " to " + std::to_string(width) + "x" + std::to_string(height) + ", rendered at " +
      std::to_string(lights.size()) + " held-out lights. Error: mean absolute difference in 8-bit levels "
      "from a double-precision evaluation of the float model, both clamped to 0..1; 8-bit rows render "
      "the model written to and read back from its 8-bit file, so their error is the file's "
      "quantisation. Each model is measured against its own float reference: how well a basis fits "
      "the photographs is the fit table's business, not this one's. Seconds: per frame (median over repeats of all lights); GL times exclude the "
      "one-time upload of the model; 'with readback' includes glReadPixels into a cv::Mat, as "
      "`ptm render --gpu` does; 'draw only' ends at glFinish. GL here is whatever EGL offers (the note "
      "below names it): on machines without a GPU that is Mesa's llvmpipe, a software rasteriser "
      "sharing the same cores, so its times say nothing about a real GPU.";
  return result;
}

}  // namespace ptm::bench
