// Helpers for bench/lights_accuracy.sh:
//   lights_tool variant IN.json OUT.json key=JSON...   top-level keys replaced (JSON merge
//                                                       patch: null removes the key)
//   lights_tool compare FOUND.lp TRUTH.lp              "mean worst n": angles in degrees
//                                                       between lights matched by basename
//   lights_tool hints SCENE.json [DX DY DR_FRACTION]   "--sphere x,y,r" for every sphere of the
//                                                       scene, moved by (DX, DY) px, r scaled
//   lights_tool score LIGHTS.json SCENE.json TRUTH.lp  one line for bench/lights_real.sh: the
//     spheres found of the scene's, their worst centre and radius errors (% of the radius),
//     then over `ok` images: count, mean and worst light error (deg), how many are off by
//     more than 5 deg; then the images and how many are suspect; then the mean of each ok
//     light's error over its stated deviation (uncertainty_deg), "-" when none states one
//   lights_tool circles LIGHTS.json                    each sphere's circle, "(cx, cy, r) which"
//     (which: the circle used, hint or rim), separated by "; "
//   lights_tool mask-circle MASK.png                   "cx cy r" of a sphere's mask: its
//     pixels above half full scale, their centroid and the radius of a disc of their area
//   lights_tool clip-level IMAGE...                    the images' clip level as the lights
//     stage estimates it (lights/saturation.h), from the whole images: "level depth_levels
//     full_scale between note", then the nonzero bins of the deficits' histogram, "d:count"
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core.hpp>
#include <string>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/lp.h"
#include "lights/image_stack.h"
#include "lights/saturation.h"

namespace {

int Variant(int argc, char** argv) {
  std::ifstream in(argv[2]);
  nlohmann::json scene = nlohmann::json::parse(in);
  for (int i = 4; i < argc; ++i) {
    const std::string kv = argv[i];
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) throw ptm::UsageError("expected key=JSON, not '" + kv + "'");
    scene.merge_patch({{kv.substr(0, eq), nlohmann::json::parse(kv.substr(eq + 1))}});
  }
  std::ofstream(argv[3]) << scene.dump(2) << "\n";
  return 0;
}

int Compare(char** argv) {
  std::map<std::string, Eigen::Vector3d> truth;
  for (const ptm::LpEntry& e : ptm::ReadLp(std::filesystem::path(argv[3])))
    truth[ptm::LpBasename(e.name)] = e.direction;
  double sum = 0, worst = 0;
  int n = 0;
  for (const ptm::LpEntry& e : ptm::ReadLp(std::filesystem::path(argv[2]))) {
    const auto it = truth.find(ptm::LpBasename(e.name));
    if (it == truth.end()) continue;
    const Eigen::Vector3d a = e.direction.normalized(), b = it->second.normalized();
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
    sum += angle, worst = std::max(worst, angle), ++n;
  }
  std::printf("%.3f %.3f %d\n", n ? sum / n : 0.0, worst, n);
  return n ? 0 : 2;
}

nlohmann::json ReadJson(const char* path) {
  std::ifstream in(path);
  if (!in) throw ptm::InputError(path, "cannot open");
  return nlohmann::json::parse(in);
}

Eigen::Vector3d Circle(const nlohmann::json& s) {
  return {s["center_px"][0].get<double>(), s["center_px"][1].get<double>(),
          s["radius_px"].get<double>()};
}

int Hints(int argc, char** argv) {
  const nlohmann::json scene = ReadJson(argv[2]);
  const double dx = argc > 3 ? std::stod(argv[3]) : 0, dy = argc > 4 ? std::stod(argv[4]) : 0,
               dr = argc > 5 ? std::stod(argv[5]) : 0;
  for (const nlohmann::json& s : scene["spheres"]) {
    const Eigen::Vector3d c = Circle(s);
    std::printf(" --sphere %.3f,%.3f,%.3f", c.x() + dx, c.y() + dy, c.z() * (1 + dr));
  }
  std::printf("\n");
  return 0;
}

int Score(char** argv) {
  const nlohmann::json found = ReadJson(argv[2]), scene = ReadJson(argv[3]);
  int matched = 0;
  double centre_pct = 0, radius_pct = 0;
  for (const nlohmann::json& t : scene["spheres"]) {
    const Eigen::Vector3d truth = Circle(t);
    double best = HUGE_VAL;
    Eigen::Vector3d nearest = Eigen::Vector3d::Zero();
    for (const nlohmann::json& f : found["spheres"]) {
      if (f.value("suspect", false)) continue;  // Flagged: not found.
      const Eigen::Vector3d g = Circle(f);
      const double d = (g.head<2>() - truth.head<2>()).norm();
      if (d < best) best = d, nearest = g;
    }
    if (!(best < truth.z())) continue;  // Not found (nothing within the disc).
    ++matched;
    centre_pct = std::max(centre_pct, 100 * best / truth.z());
    radius_pct = std::max(radius_pct, 100 * std::abs(nearest.z() - truth.z()) / truth.z());
  }
  std::map<std::string, Eigen::Vector3d> truth;
  for (const ptm::LpEntry& e : ptm::ReadLp(std::filesystem::path(argv[4])))
    truth[ptm::LpBasename(e.name)] = e.direction;
  int ok = 0, bad = 0, suspect = 0, images = 0, rated = 0;
  double sum = 0, worst = 0, ratio = 0;
  for (const nlohmann::json& im : found["images"]) {
    ++images;
    suspect += im["status"] == "suspect";
    if (im["status"] != "ok" || !im.contains("light_in_camera")) continue;
    const std::string name = std::filesystem::path(im["path"].get<std::string>()).filename();
    const Eigen::Vector3d a(im["light_in_camera"][0].get<double>(),
                            im["light_in_camera"][1].get<double>(),
                            im["light_in_camera"][2].get<double>());
    const Eigen::Vector3d b = truth.at(name);
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
    sum += angle, worst = std::max(worst, angle), ++ok, bad += angle > 5;
    const nlohmann::json& u = im.value("uncertainty_deg", nlohmann::json(nullptr));
    if (u.is_number() && u.get<double>() > 0) ratio += angle / u.get<double>(), ++rated;
  }
  std::printf("%d/%zu %.2f %.2f %d %.3f %.3f %d %d %d %s\n", matched, scene["spheres"].size(),
              centre_pct, radius_pct, ok, ok ? sum / ok : 0.0, worst, bad, images, suspect,
              rated ? std::to_string(ratio / rated).substr(0, 5).c_str() : "-");
  return 0;
}

int Circles(char** argv) {
  const nlohmann::json found = ReadJson(argv[2]);
  std::string line;
  for (const nlohmann::json& f : found["spheres"]) {
    const Eigen::Vector3d g = Circle(f);
    char buffer[120];
    std::snprintf(buffer, sizeof(buffer), "%s(%.2f, %.2f, %.2f) %s", line.empty() ? "" : "; ",
                  g.x(), g.y(), g.z(), f.value("circle", std::string("?")).c_str());
    line += buffer;
  }
  std::printf("%s\n", line.c_str());
  return 0;
}

int MaskCircle(char** argv) {
  const cv::Mat mask = ptm::ReadImage(argv[2]);
  const double half = ptm::FullScale(mask.depth()) / 2;
  double n = 0, sx = 0, sy = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      double v = 0;
      if (mask.depth() == CV_8U)
        v = mask.ptr<uint8_t>(y)[x * mask.channels()];
      else if (mask.depth() == CV_16U)
        v = mask.ptr<uint16_t>(y)[x * mask.channels()];
      else
        v = mask.ptr<float>(y)[x * mask.channels()];
      if (v > half) n += 1, sx += x, sy += y;
    }
  if (n == 0) throw ptm::InputError(argv[2], "no pixel of the mask is set");
  std::printf("%.3f %.3f %.3f\n", sx / n, sy / n, std::sqrt(n / std::numbers::pi));
  return 0;
}

int ClipLevelOf(int argc, char** argv) {
  ptm::lights::ClipEvidence evidence;
  int depth = -1;
  for (int i = 2; i < argc; ++i) {
    const cv::Mat image = ptm::ReadImage(argv[i]);
    if (depth >= 0 && image.depth() != depth)
      throw ptm::InputError(argv[i], "a bit depth other than the first image's");
    depth = image.depth();
    ptm::lights::AddClipEvidence(
        ptm::lights::GreyCrop(image, cv::Rect(0, 0, image.cols, image.rows)), depth, &evidence);
  }
  const ptm::lights::ClipLevel c = ptm::lights::EstimateClipLevel(evidence, depth);
  std::printf("%.6f %d %ld %ld %s\n", c.level, c.depth_levels, c.full_scale, c.between,
              c.note.c_str());
  size_t deepest = 0;
  for (size_t d = 0; d < evidence.deficits.size(); ++d)
    if (evidence.deficits[d] > 0) deepest = d;
  for (size_t d = 0; d <= deepest; ++d)
    if (evidence.deficits[d] > 0 || d == deepest)
      std::printf("%zu:%ld%s", d, evidence.deficits[d], d == deepest ? "\n" : " ");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "variant" && argc >= 4) return Variant(argc, argv);
    if (cmd == "compare" && argc == 4) return Compare(argv);
    if (cmd == "hints" && (argc == 3 || argc == 6)) return Hints(argc, argv);
    if (cmd == "score" && argc == 5) return Score(argv);
    if (cmd == "mask-circle" && argc == 3) return MaskCircle(argv);
    if (cmd == "circles" && argc == 3) return Circles(argv);
    if (cmd == "clip-level" && argc >= 3) return ClipLevelOf(argc, argv);
    std::fprintf(
        stderr,
        "usage: lights_tool variant IN.json OUT.json key=JSON... | compare FOUND.lp TRUTH.lp | "
        "hints SCENE.json [DX DY DR] | score LIGHTS.json SCENE.json TRUTH.lp | mask-circle "
        "MASK.png | circles LIGHTS.json | clip-level IMAGE...\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lights_tool: %s\n", e.what());
    return 2;
  }
}
