// Helpers for bench/lights_accuracy.sh:
//   lights_tool variant IN.json OUT.json key=JSON...   top-level keys replaced (JSON merge
//                                                       patch: null removes the key)
//   lights_tool compare FOUND.lp TRUTH.lp              "mean worst n": angles in degrees
//                                                       between lights matched by basename
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "capture/base/error.h"
#include "capture/lp.h"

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

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "variant" && argc >= 4) return Variant(argc, argv);
    if (cmd == "compare" && argc == 4) return Compare(argv);
    std::fprintf(
        stderr,
        "usage: lights_tool variant IN.json OUT.json key=JSON... | compare FOUND.lp TRUTH.lp\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lights_tool: %s\n", e.what());
    return 2;
  }
}
