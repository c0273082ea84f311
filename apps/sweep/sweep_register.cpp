// Register: the methods (nominal angles, features, ecc, turntable model, relit refinement) and
// their accuracy-for-time knobs (ECC pyramid levels and iterations, relit iterations and levels,
// detector, working size), on a turntable capture whose nominal angles are off as a real
// turntable's are. Error: mean displacement of the image corners under the registration against
// the simulator's true transform, pixels (register/register.h's public API only).
#include <cmath>
#include <fstream>

#include "apps/sweep/scenes.h"
#include "capture/base/error.h"
#include "capture/manifest.h"
#include "register/register.h"

namespace ptm::bench {
namespace {
constexpr double kOkLimitPx = 1;  // An ok image further off is a confident wrong answer (issue 12).
namespace fs = std::filesystem;

struct RegisterSetting {
  std::string name;
  RegisterOptions reg;
};

std::vector<RegisterSetting> RegisterSettings(const BenchOptions& o) {
  std::vector<RegisterSetting> s;
  auto add = [&](const std::string& name, const std::string& methods, auto edit) {
    RegisterSetting x;
    x.name = name;
    x.reg.methods = methods;
    edit(x.reg);
    s.push_back(x);
  };
  auto none = [](RegisterOptions&) {};
  add("nominal angles only", "nominal", none);
  add("features,turntable", "features,turntable", none);
  // Without the relit step nothing checks the images (the self-check needs its predictions):
  // rows with ok images over a pixel off are not eligible, so even the tiny run has auto.
  add("search,features,turntable,relit (auto)", "auto", none);
  if (o.tiny) return s;
  add("features (sift)", "features", none);
  if (!o.quick) {
    add("features (orb)", "features", [](RegisterOptions& r) { r.features.detector = "orb"; });
    add("features (akaze)", "features", [](RegisterOptions& r) { r.features.detector = "akaze"; });
  }
  add("ecc from nominal start", "ecc", none);
  for (int levels : o.quick ? std::vector<int>{1, 3} : std::vector<int>{1, 2, 3, 4})
    add("features,ecc, " + std::to_string(levels) + " pyramid level" + (levels > 1 ? "s" : "") +
            (levels == 3 ? " (default)" : ""),
        "features,ecc", [levels](RegisterOptions& r) { r.ecc.pyramid_levels = levels; });
  for (int it : o.quick ? std::vector<int>{10} : std::vector<int>{10, 30})
    add("features,ecc, " + std::to_string(it) + " ECC iterations", "features,ecc",
        [it](RegisterOptions& r) { r.ecc.iterations = it; });
  add("search,turntable,relit", "search,turntable,relit", none);
  add("features,turntable,relit (no search)", "features,turntable,relit", none);
  for (int it : o.quick ? std::vector<int>{4} : std::vector<int>{4, 8})
    add("auto, " + std::to_string(it) + " coarse relit iterations", "auto",
        [it](RegisterOptions& r) { r.relit_iterations = it; });
  if (!o.quick) {
    add("auto, 1 relit level", "auto", [](RegisterOptions& r) { r.relit_levels = 1; });
    add("auto, 2 relit levels, 6 iterations (the default before)", "auto",
        [](RegisterOptions& r) { r.relit_levels = 2, r.relit_iterations = 6; });
    add("features,turntable,relit, ECC alignment", "features,turntable,relit",
        [](RegisterOptions& r) { r.relit_align = "ecc"; });
    add("features,ecc,turntable", "features,ecc,turntable", none);
    add("features,turntable,relit, work size 200", "features,turntable,relit",
        [](RegisterOptions& r) { r.work_size = 200; });
  }
  return s;
}

struct Truth {
  Eigen::Vector2d center{0, 0};
  std::vector<double> angles_deg;
};

Truth ReadTruth(const fs::path& path) {
  std::ifstream in(path);
  Truth t;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    t.center = {j.at("center_px").at(0).get<double>(), j.at("center_px").at(1).get<double>()};
    t.angles_deg = j.at("angles_deg").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), e.what());
  }
  return t;
}

// The true reference_from_image of an image turned by `deg` about `c`: in pixel coordinates
// (y down) the rotation matrix of +deg (register/transform.h states the convention).
cv::Matx33d TrueTransform(double deg, const Eigen::Vector2d& c) {
  const double a = deg * M_PI / 180, cs = std::cos(a), sn = std::sin(a);
  return {cs, -sn, c.x() - cs * c.x() + sn * c.y(), sn, cs, c.y() - sn * c.x() - cs * c.y(), 0, 0, 1};
}

cv::Point2d Apply(const cv::Matx33d& m, double x, double y) {
  const cv::Vec3d v = m * cv::Vec3d(x, y, 1);
  return {v[0] / v[2], v[1] / v[2]};
}

// Mean distance of the four corner pixels' centres under `a` and `b`.
double CornerError(const cv::Matx33d& a, const cv::Matx33d& b, cv::Size size) {
  double sum = 0;
  for (double x : {0.0, size.width - 1.0})
    for (double y : {0.0, size.height - 1.0}) sum += cv::norm(Apply(a, x, y) - Apply(b, x, y));
  return sum / 4;
}

// The manifest's nominal angles are the simulator's exact ones; a turntable's own are off by
// up to a degree or two. Deterministic offsets within +-1.5 degrees (none on the reference).
Capture WithNominalErrors(Capture capture) {
  for (size_t i = 1; i < capture.images.size(); ++i)
    if (capture.images[i].turntable_deg) *capture.images[i].turntable_deg += 1.5 * std::sin(2.39996 * i);
  return capture;
}

void SweepScene(const BenchOptions& o, const SimScene& scene, StageResult* result) {
  const Capture capture = WithNominalErrors(ReadCapture(scene.capture));
  const Truth truth = ReadTruth(scene.dir / "truth" / "turntable.json");
  if (truth.angles_deg.size() != capture.images.size())
    throw InputError((scene.dir / "truth" / "turntable.json").string(), "angle count differs from the capture");
  for (RegisterSetting s : RegisterSettings(o)) {
    s.reg.threads = o.threads;
    s.reg.quiet = true;
    s.reg.overlays = false;
    RegisterResult r;
    BenchRow row;
    try {
      s.reg.Check();
      row.seconds = MedianSeconds(o.Repeats(), [&] { r = RegisterImages(capture, s.reg); });
    } catch (const Error& e) {
      result->notes.push_back("register " + scene.name + " | " + s.name + ": failed: " + e.what());
      Say(o, result->notes.back());
      continue;
    }
    const int ref = r.summary.reference;
    double sum = 0, worst = 0;
    int n = 0, failed = 0, fallback = 0, suspect = 0, ok_off = 0;
    for (size_t i = 0; i < r.images.size(); ++i) {
      if (static_cast<int>(i) == ref) continue;
      const ImageRegistration& im = r.images[i];
      if (im.status == RegisterStatus::kFailed) {
        ++failed;
        continue;
      }
      if (im.status == RegisterStatus::kFallback) ++fallback;
      const double e = CornerError(im.reference_from_image,
                                   TrueTransform(truth.angles_deg[i] - truth.angles_deg[static_cast<size_t>(ref)], truth.center),
                                   r.size);
      sum += e, worst = std::max(worst, e), ++n;
      suspect += im.status == RegisterStatus::kSuspect;
      ok_off += im.status == RegisterStatus::kOk && e > kOkLimitPx;
    }
    row.stage = "register";
    row.scene = scene.name;
    row.setting = s.name;
    row.error = n ? sum / n : NAN;
    row.error_unit = "px";
    row.time_unit = "register " + std::to_string(scene.images) + " images " + std::to_string(scene.width) + "x" +
                    std::to_string(scene.height) + " in memory";
    row.repeats = o.Repeats();
    // An image more than a pixel off called ok is a confident wrong answer: not eligible.
    row.eligible = failed == 0 && ok_off == 0 && n > 0;
    row.detail = "worst " + Fixed(worst, 3) + " px" + (fallback ? ", " + std::to_string(fallback) + " fallback" : "") +
                 (suspect ? ", " + std::to_string(suspect) + " suspect" : "") +
                 (ok_off ? ", " + std::to_string(ok_off) + " ok but over 1 px off" : "") +
                 (failed ? ", " + std::to_string(failed) + " failed" : "");
    AddRow(o, result, std::move(row));
  }
}

}  // namespace

StageResult SweepRegister(const BenchOptions& o) {
  StageResult result;
  SweepScene(o, PrepareScene(o, "turntable", o.tiny ? "turntable_tiny" : "turntable", o.tiny ? TinyPatch(12, 0) : nlohmann::json::object()),
             &result);
  if (!o.tiny && !o.quick)
    SweepScene(o, PrepareScene(o, "turntable_hard", "turntable_hard", nlohmann::json::object()), &result);
  result.description =
      "Scene: samples/turntable.json (the object turns 0-25 degrees over 40 images inside a static "
      "dark surround, cast shadows, sensor noise, 400x300). The manifest's nominal angles are the "
      "truth plus deterministic offsets of up to +-1.5 degrees (1.5 sin(2.4 i)), as a real "
      "turntable's are. Error: mean over the non-reference images of the mean displacement of the "
      "four image corners between the registration and the true transform (truth/turntable.json), "
      "pixels; the worst beside it. A row with a failed image, or an ok one more than 1 px off, is "
      "not eligible for the Pareto front. Without --quick also samples/turntable_hard.json "
      "(periodic texture, the whole frame turning at random within +-25 degrees, a ball on the "
      "table). "
      "Seconds: RegisterImages in memory (reading, estimation; no images or overlays written).";
  return result;
}

}  // namespace ptm::bench
