#include "apps/sweep/scenes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "capture/sim/simulate.h"

namespace ptm::bench {
namespace fs = std::filesystem;

namespace {

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

fs::path SamplesDir(const BenchOptions& o) {
  if (!o.samples_dir.empty()) return o.samples_dir;
  if (fs::exists("samples/relief.json")) return "samples";
  return PTM_SAMPLES_DIR;  // The source tree's samples/ (compiled in).
}

}  // namespace

SimScene PrepareScene(const BenchOptions& options, const std::string& sample, const std::string& name,
                      const nlohmann::json& patch) {
  const fs::path sample_path = SamplesDir(options) / (sample + ".json");
  nlohmann::json scene;
  try {
    scene = nlohmann::json::parse(ReadText(sample_path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(sample_path.string(), fs::exists(sample_path) ? e.what() : "cannot read the sample scene (--samples)");
  }
  scene.merge_patch(patch);
  const std::string text = scene.dump(2) + "\n";
  SimScene s;
  s.name = name;
  s.dir = options.out_dir / "scenes" / name;
  s.capture = s.dir / "capture.json";
  // The scene a folder was simulated from, written after the simulation succeeded.
  const fs::path stamp = s.dir / "bench_scene.json";
  if (!fs::exists(s.capture) || ReadText(stamp) != text) {
    Say(options, "simulating " + sample + " into " + s.dir.string());
    EnsureDirectory(s.dir);
    const fs::path scene_path = options.out_dir / "scenes" / (name + ".json");
    WriteFileAtomic(scene_path, text);
    fs::remove(stamp);
    Simulate(scene_path, s.dir, SimulateOptions{true});
    WriteFileAtomic(stamp, text);
  }
  const Capture capture = ReadCapture(s.capture);
  s.images = static_cast<int>(capture.images.size());
  s.width = scene["image"]["width"].get<int>();
  s.height = scene["image"]["height"].get<int>();
  return s;
}

nlohmann::json TinyPatch(int lights, int heldout) {
  nlohmann::json patch = {{"lights", {{"count", lights}}}, {"heldout_lights", nullptr}};
  if (heldout > 0) patch["heldout_lights"] = {{"count", heldout}};
  return patch;
}

Heldout ReadHeldout(const SimScene& scene) {
  const fs::path lp = scene.dir / "truth" / "heldout.lp";
  Heldout h;
  for (const LpEntry& e : ReadLp(lp)) {
    const fs::path image = ResolveLpImage(e.name, lp.parent_path());
    if (image.empty()) throw InputError(lp.string(), "held-out image '" + e.name + "' not found");
    h.images.push_back(image);
    h.lights.push_back(e.direction);
  }
  if (h.images.empty()) throw InputError(lp.string(), "no held-out lights");
  return h;
}

double Median(std::vector<double> t) {
  if (t.empty()) return 0;
  std::sort(t.begin(), t.end());
  const size_t n = t.size();
  return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

double MedianSeconds(int repeats, const std::function<void()>& fn) {
  std::vector<double> t;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return Median(t);
}

void Say(const BenchOptions& options, const std::string& line) {
  if (!options.quiet) std::fprintf(stderr, "bench: %s\n", line.c_str());
}

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
}

void AddRow(const BenchOptions& options, StageResult* result, BenchRow row) {
  Say(options, row.stage + " " + row.scene + " | " + row.setting + ": " + Fixed(row.error, 4) + " " +
                   row.error_unit + " in " + Fixed(row.seconds, 4) + " s" +
                   (row.detail.empty() ? "" : " (" + row.detail + ")"));
  result->rows.push_back(std::move(row));
}

}  // namespace ptm::bench
