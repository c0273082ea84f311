// Helpers for bench/register_bench.sh:
//   register_tool score REGISTRATION.json TRUTH/turntable.json
//       corner error of every registered image against the simulator's truth: prints
//       "mean_px M worst_px W angle_rms_deg A center_err_px C images N failed F ok K suspect S
//       ok_over_1px B" (mean and worst over every image not failed, suspect ones included; B:
//       images with status ok more than 1 px off, which the self-check must not let through)
//   register_tool perturb CAPTURE.json OUT.json SIGMA_DEG SEED
//       a copy of the manifest whose turntable_deg are off by up to SIGMA_DEG (uniform), as a
//       turntable's nominal angles would be
//   register_tool strip CAPTURE.json OUT.json
//       a copy without turntable_deg (registration from features alone)
//   register_tool truth CAPTURE.json TRUTH/turntable.json OUT.json
//       a copy whose turntable_deg are the truth (for `ptm register --method nominal`)
//   register_tool masks REGISTRATION.json TRUTH/turntable.json
//       every registered image's validity mask against the truth: a pixel truly seen is inside
//       the turning disc (surround_radius_px) and takes every cubic tap from inside the frame at
//       the true transform. Prints "leak_mean L leak_worst LW surround_mean S lost_mean O
//       lost_worst OW images N" (leak: share of the pixels beyond the turned frame (a cubic tap
//       outside) the mask calls valid; surround: share of the static surround's pixels inside
//       the frame it calls valid; lost: share of the truly seen ones it calls invalid; over the
//       images not failed)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "capture/base/atomic_file.h"
#include "capture/codecs/image_io.h"
#include "capture/manifest.h"
#include "register/registration_io.h"
#include "register/transform.h"
#include "register/valid_masks.h"

namespace {
using nlohmann::json;

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return json::parse(in);
}

int Score(const std::string& registration, const std::string& truth_path) {
  const ptm::RegistrationFile reg = ptm::ReadRegistration(registration);
  const json truth = ReadJson(truth_path);
  const Eigen::Vector2d c(truth["center_px"][0].get<double>(), truth["center_px"][1].get<double>());
  const std::vector<double> angles = truth["angles_deg"].get<std::vector<double>>();
  const double ref = angles.at(static_cast<size_t>(reg.reference));
  double sum = 0, worst = 0, angle2 = 0;
  int n = 0, failed = 0, ok = 0, suspect = 0, ok_over = 0;
  for (size_t i = 0; i < reg.images.size(); ++i) {
    const ptm::RegistrationFileImage& im = reg.images[i];
    if (im.status == ptm::RegisterStatus::kFailed) {
      ++failed;
      continue;
    }
    const cv::Matx33d t = ptm::reg::TurntableReferenceFromImage(angles[i] - ref, c);
    const ptm::reg::CornerError e =
        ptm::reg::CornerDisplacement(im.reference_from_image, t, reg.size);
    sum += e.mean_px;
    ok += im.status == ptm::RegisterStatus::kOk;
    suspect += im.status == ptm::RegisterStatus::kSuspect;
    ok_over += im.status == ptm::RegisterStatus::kOk && e.mean_px > 1;
    worst = std::max(worst, e.max_px);
    const double da = ptm::reg::RotationDeg(im.reference_from_image) - (angles[i] - ref);
    angle2 += da * da;
    ++n;
  }
  const double center_err = reg.center_px ? (*reg.center_px - c).norm() : NAN;
  std::printf(
      "mean_px %.4f worst_px %.4f angle_rms_deg %.5f center_err_px %.4f images %d failed %d "
      "ok %d suspect %d ok_over_1px %d\n",
      n ? sum / n : NAN, worst, n ? std::sqrt(angle2 / n) : NAN, center_err, n, failed, ok, suspect,
      ok_over);
  return 0;
}

int Masks(const std::string& registration, const std::string& truth_path) {
  const ptm::RegistrationFile reg = ptm::ReadRegistration(registration);
  const json file = ReadJson(registration), truth = ReadJson(truth_path);
  const Eigen::Vector2d c(truth["center_px"][0].get<double>(), truth["center_px"][1].get<double>());
  const std::vector<double> angles = truth["angles_deg"].get<std::vector<double>>();
  const double ref = angles.at(static_cast<size_t>(reg.reference));
  const ptm::reg::Disc disc{c, truth.value("surround_radius_px", 1e9)};
  const std::filesystem::path dir = std::filesystem::path(registration).parent_path();
  double leak_sum = 0, surround_sum = 0, leak_worst = 0, lost_sum = 0, lost_worst = 0;
  int n = 0;
  for (size_t i = 0; i < reg.images.size(); ++i) {
    if (reg.images[i].status == ptm::RegisterStatus::kFailed) continue;
    const cv::Mat mask = ptm::ReadImage(dir / file["images"][i]["valid_mask"].get<std::string>());
    if (mask.size() != reg.size)
      throw std::runtime_error("mask of image " + std::to_string(i) + " unreadable");
    const cv::Matx33d t = ptm::reg::TurntableReferenceFromImage(angles[i] - ref, c);
    const ptm::reg::KernelSupport cubic = ptm::reg::SupportOf("cubic");
    const cv::Mat framed = ptm::reg::ValidInReference(cv::Mat(), reg.size, reg.size, t, cubic);
    const cv::Mat source = ptm::reg::SourceValidity(cv::Mat(), cv::Mat(), disc, t, reg.size);
    const cv::Mat seen = ptm::reg::ValidInReference(source, reg.size, reg.size, t, cubic);
    const auto share = [](const cv::Mat& part, const cv::Mat& of) {
      return cv::countNonZero(part) / std::max(1.0, 1.0 * cv::countNonZero(of));
    };
    const cv::Mat valid = mask != 0, beyond = framed == 0, surround = (framed != 0) & (seen == 0);
    const double leak = share(valid & beyond, beyond), lost = share(~valid & seen, seen);
    surround_sum += share(valid & surround, surround);
    leak_sum += leak, lost_sum += lost, ++n;
    leak_worst = std::max(leak_worst, leak), lost_worst = std::max(lost_worst, lost);
  }
  std::printf(
      "leak_mean %.4f leak_worst %.4f surround_mean %.4f lost_mean %.4f lost_worst %.4f images "
      "%d\n",
      n ? leak_sum / n : NAN, leak_worst, n ? surround_sum / n : NAN, n ? lost_sum / n : NAN,
      lost_worst, n);
  return 0;
}

int Rewrite(const std::string& in, const std::string& out, const std::vector<double>& angles) {
  json j = ReadJson(in);
  for (size_t i = 0; i < j["images"].size(); ++i) j["images"][i]["turntable_deg"] = angles.at(i);
  // Image paths stay relative to the original manifest's folder: write beside it.
  ptm::WriteFileAtomic(out, j.dump(2) + "\n");
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "score" && argc == 4) return Score(argv[2], argv[3]);
    if (cmd == "perturb" && argc == 6) {
      json j = ReadJson(argv[2]);
      std::mt19937 rng(static_cast<unsigned>(std::stoul(argv[5])));
      std::uniform_real_distribution<double> u(-std::stod(argv[4]), std::stod(argv[4]));
      std::vector<double> angles;
      for (size_t i = 0; i < j["images"].size(); ++i)
        angles.push_back(j["images"][i].value("turntable_deg", 0.0) + (i ? u(rng) : 0.0));
      return Rewrite(argv[2], argv[3], angles);
    }
    if (cmd == "strip" && argc == 4) {  // No nominal angles: registration from features alone.
      json j = ReadJson(argv[2]);
      for (json& im : j["images"]) im.erase("turntable_deg");
      ptm::WriteFileAtomic(argv[3], j.dump(2) + "\n");
      return 0;
    }
    if (cmd == "masks" && argc == 4) return Masks(argv[2], argv[3]);
    if (cmd == "truth" && argc == 5)
      return Rewrite(argv[2], argv[4], ReadJson(argv[3])["angles_deg"].get<std::vector<double>>());
    std::fprintf(stderr,
                 "usage: register_tool score REG.json TRUTH.json | perturb IN OUT SIGMA SEED | "
                 "strip IN OUT | truth IN TRUTH OUT | masks REG.json TRUTH.json\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "register_tool: %s\n", e.what());
    return 2;
  }
}
