// Simulate(): reads the scene, builds the object once, renders the photographs and the held-out
// truth in parallel (one image per task) and writes the manifest, .lp files and truth maps.
#include "capture/sim/simulate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <numbers>
#include <sstream>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "capture/sim/lamp.h"
#include "capture/sim/lights.h"
#include "capture/sim/output.h"
#include "capture/sim/random.h"
#include "capture/sim/render.h"
#include "capture/sim/scene.h"
#include "capture/sim/surface.h"

namespace ptm {
namespace fs = std::filesystem;
using sim::Scene;

namespace {
constexpr uint64_t kNoiseStream = 0x6E6F697365ull;  // "noise"
// Held-out lights closer than this to a capture light would not test generalisation.
constexpr double kMinHeldoutSeparationDeg = 0.05;

struct ImageJob {
  fs::path path;
  sim::RenderRequest request;
  sim::OutputFormat format;
};

std::string NumberedName(const char* stem, size_t i, size_t count, const std::string& ext) {
  const size_t digits = std::max<size_t>(3, std::to_string(count > 0 ? count - 1 : 0).size());
  const std::string number = std::to_string(i);
  return stem + std::string(digits - std::min(digits, number.size()), '0') + number + ext;
}

// Lights in the object frame of each capture image (the turntable undone).
std::vector<Eigen::Vector3d> CaptureLightsInObject(const Scene& scene,
                                                   const sim::LightSet& lights) {
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < lights.directions.size(); ++i)
    out.push_back(scene.turntable
                      ? sim::RotateAboutZ(lights.directions[i], -scene.turntable->angles_deg[i])
                      : lights.directions[i]);
  return out;
}

void CheckHeldoutDistinct(const Scene& scene, const std::vector<Eigen::Vector3d>& capture,
                          const sim::LightSet& heldout) {
  const double min_cos = std::cos(kMinHeldoutSeparationDeg * std::numbers::pi / 180);
  for (size_t h = 0; h < heldout.directions.size(); ++h)
    for (size_t i = 0; i < capture.size(); ++i)
      if (heldout.directions[h].dot(capture[i]) > min_cos)
        throw InputError(scene.source,
                         "heldout_lights: light " + std::to_string(h) +
                             " coincides with capture light " + std::to_string(i) +
                             " (object frame); held-out lights must differ from them");
}

// The photographs (with noise, the near lamp and the flash power) and then the held-out truth
// renders (noise-free, reference pose, distant lights at power 1, 8-bit PNG for JPEG scenes since
// truth must not carry compression artefacts).
std::vector<ImageJob> MakeJobs(const Scene& scene, const sim::LightSet& lights,
                               const std::vector<Eigen::Vector3d>& lights_in_object,
                               const sim::LightSet* heldout, const fs::path& out_dir) {
  std::vector<ImageJob> jobs;
  const size_t n = lights.directions.size();
  for (size_t i = 0; i < n; ++i) {
    ImageJob job;
    job.path = out_dir / "images" / NumberedName("img_", i, n, scene.output.Extension());
    job.request.light_in_camera = lights.directions[i];
    job.request.light_in_object = lights_in_object[i];
    job.request.turntable_deg = scene.turntable ? scene.turntable->angles_deg[i] : 0;
    job.request.noise_stream = sim::Hash(scene.seed, kNoiseStream, i);
    if (scene.near_lamp)
      job.request.lamp_px = sim::LampPosition(*scene.near_lamp, lights.directions[i]);
    job.request.power = sim::FlashPower(scene, i);
    job.format = scene.output.format;
    jobs.push_back(job);
  }
  if (!heldout) return jobs;
  const sim::OutputFormat truth_format = scene.output.format == sim::OutputFormat::kJpeg
                                             ? sim::OutputFormat::kPng8
                                             : scene.output.format;
  const std::string truth_ext = truth_format == sim::OutputFormat::kExr ? ".exr" : ".png";
  const size_t m = heldout->directions.size();
  for (size_t i = 0; i < m; ++i) {
    ImageJob job;
    job.path = out_dir / "truth" / "heldout" / NumberedName("held_", i, m, truth_ext);
    job.request.light_in_camera = job.request.light_in_object = heldout->directions[i];
    job.format = truth_format;
    jobs.push_back(job);
  }
  return jobs;
}

// How the scene's 8- and 16-bit files encode its linear light: the sRGB curve when the output
// says so, else a power when the response ends in one (code = y^gamma), else as it is.
Encoding FilesEncoding(const sim::Scene& scene) {
  const std::string why = "ptm simulate: the scene's output encoding";
  if (scene.output.encoding == sim::OutputEncoding::kSrgb) return Encoding::Srgb(why);
  if (scene.response && std::abs(scene.response->gamma - 1) > 1e-9)
    return Encoding::Gamma(1 / scene.response->gamma, "ptm simulate: the scene's response gamma");
  return Encoding::Linear(why);
}

void WriteRender(const ImageJob& job, const cv::Mat& rgb, const sim::OutputSpec& output, const Encoding& encoding,
                 sim::RenderBuffers* buffers) {
  const cv::Mat& pixels = sim::ToFilePixels(rgb, output, job.format, buffers);
  if (job.format == sim::OutputFormat::kExr) {
    WriteExrImage(job.path, pixels, false);
    return;
  }
  // Tagged as a camera tags its files: sRGB (a PNG chunk, a JPEG's Exif colour space), or a
  // PNG's gAMA 1.0 for linear values (a JPEG has no tag for those: the manifest says it).
  ImageWriteOptions write;
  write.jpeg_quality = output.jpeg_quality;
  const bool srgb = output.encoding == sim::OutputEncoding::kSrgb;
  if (srgb || job.format != sim::OutputFormat::kJpeg) write.encoding_tag = encoding;
  WriteImageAtomic(job.path, pixels, write);
}

// One worker per thread, each with its own reusable buffers, taking tasks in order: first the
// truth-map writers (slow, large files, so they overlap the renders), then the images. The first
// failure (lowest index) is rethrown after all workers stop.
void RunAll(const Scene& scene, const sim::ObjectMaps& maps,
            const std::vector<std::function<void()>>& writers, const std::vector<ImageJob>& jobs,
            bool quiet) {
  Progress progress("simulate", static_cast<long>(jobs.size()), quiet);
  const size_t tasks = writers.size() + jobs.size();
  std::atomic<size_t> next{0};
  std::mutex mutex;
  size_t failed_index = tasks;
  std::string failure;
  const int workers = std::max(1, std::min(cv::getNumThreads(), static_cast<int>(tasks)));
  cv::parallel_for_(
      cv::Range(0, workers),
      [&](const cv::Range& range) {
        for (int w = range.start; w < range.end; ++w) {
          sim::RenderBuffers buffers;
          for (size_t t = next++; t < tasks; t = next++) {
            try {
              if (t < writers.size()) {
                writers[t]();
                continue;
              }
              const ImageJob& job = jobs[t - writers.size()];
              WriteRender(job, sim::RenderImage(scene, maps, job.request, &buffers),
                          scene.output, FilesEncoding(scene), &buffers);
              progress.Advance();
            } catch (const std::exception& e) {
              std::lock_guard lock(mutex);
              if (t < failed_index) failed_index = t, failure = e.what();
            }
          }
        }
      },
      workers);
  if (!failure.empty()) throw InputError(failure);
}

void WriteLightFiles(const std::vector<ImageJob>& jobs, size_t captures,
                     const std::vector<Eigen::Vector3d>& lights_in_object, const fs::path& truth) {
  std::vector<LpEntry> camera, object, heldout;
  for (size_t i = 0; i < captures; ++i) {
    camera.push_back({jobs[i].path.filename().string(), jobs[i].request.light_in_camera});
    object.push_back({jobs[i].path.filename().string(), lights_in_object[i]});
  }
  for (size_t i = captures; i < jobs.size(); ++i)
    heldout.push_back(
        {"heldout/" + jobs[i].path.filename().string(), jobs[i].request.light_in_object});
  WriteLp(truth / "lights_camera.lp", camera);
  WriteLp(truth / "lights_object.lp", object);
  if (!heldout.empty()) WriteLp(truth / "heldout.lp", heldout);
}

// kind turntable: light_in_camera and turntable_deg (the fit needs `ptm register` to undo the
// rotation); kind manual: light_in_camera and light_in_object, which coincide.
Capture MakeCapture(const Scene& scene, const std::vector<ImageJob>& jobs,
                    const sim::LightSet& lights, const fs::path& scene_path) {
  Capture capture;
  capture.kind = scene.turntable ? CaptureKind::kTurntable : CaptureKind::kManual;
  for (size_t i = 0; i < lights.directions.size(); ++i) {
    CaptureImage image;
    image.path = fs::absolute(jobs[i].path);
    image.light_in_camera = lights.directions[i];
    if (scene.turntable)
      image.turntable_deg = scene.turntable->angles_deg[i];
    else
      image.light_in_object = lights.directions[i];
    image.arc_elevation_deg = lights.arc_elevation_deg[i];
    capture.images.push_back(image);
  }
  // Spheres with "hint": false are left for a detector to find (they stay in the truth).
  for (const sim::SphereSpec& s : scene.spheres)
    if (s.hint) capture.spheres.push_back({s.center_px, s.radius_px});
  capture.notes = "simulated by ptm simulate from " + scene_path.filename().string() + " (" +
                  scene.Effects() + ")";
  // The simulator knows how it encoded its files, as a camera's tags say it.
  capture.encoding = FilesEncoding(scene);
  return capture;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}
}  // namespace

SimulateSummary Simulate(const fs::path& scene_path, const fs::path& out_dir,
                         const SimulateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string scene_text = ReadText(scene_path);
  const Scene scene = sim::ParseScene(scene_text, scene_path.string());
  const sim::LightSet lights = sim::GenerateLights(scene.lights);
  const std::vector<Eigen::Vector3d> lights_in_object = CaptureLightsInObject(scene, lights);
  std::optional<sim::LightSet> heldout;
  if (scene.heldout_lights) {
    heldout = sim::GenerateLights(*scene.heldout_lights);
    CheckHeldoutDistinct(scene, lights_in_object, *heldout);
  }
  const fs::path truth = out_dir / "truth";
  EnsureDirectory(out_dir / "images");
  EnsureDirectory(heldout ? truth / "heldout" : truth);
  const sim::ObjectMaps maps = sim::BuildObjectMaps(scene);
  const std::vector<ImageJob> jobs =
      MakeJobs(scene, lights, lights_in_object, heldout ? &*heldout : nullptr, out_dir);
  const sim::TruthMaps truth_maps = sim::MakeTruthMaps(scene, maps);
  RunAll(scene, maps, sim::TruthMapWriters(truth_maps, truth), jobs, options.quiet);

  WriteLightFiles(jobs, lights.directions.size(), lights_in_object, truth);
  std::vector<std::string> names;
  for (size_t i = 0; i < lights.directions.size(); ++i)
    names.push_back(jobs[i].path.filename().string());
  if (scene.turntable) sim::WriteTurntableTruth(scene, names, truth / "turntable.json");
  if (scene.near_lamp || scene.flash) {
    std::vector<sim::LampTruth> lamps;
    for (size_t i = 0; i < names.size(); ++i)
      lamps.push_back(
          {names[i], lights.directions[i], jobs[i].request.lamp_px, jobs[i].request.power});
    sim::WriteLampTruth(scene, lamps, truth / "lamps.json");
  }
  WriteFileAtomic(truth / "scene.json", scene_text);
  SimulateSummary summary;
  summary.capture_path = out_dir / "capture.json";
  WriteCapture(summary.capture_path, MakeCapture(scene, jobs, lights, scene_path));

  summary.images = static_cast<int>(lights.directions.size());
  summary.heldout = heldout ? static_cast<int>(heldout->directions.size()) : 0;
  summary.width = scene.width, summary.height = scene.height;
  summary.effects = scene.Effects();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace ptm
