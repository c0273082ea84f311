#include "capture/sim/output.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/atomic_file.h"
#include "capture/codecs/image_io.h"
#include "capture/sim/render.h"
#include "capture/sim/spheres.h"

namespace ptm::sim {
namespace fs = std::filesystem;

namespace {
// Paints the spheres into the truth maps: their normals and albedo where the pixel centre is on
// a sphere, and 0 in the mask wherever any of the pixel may show one, its backdrop or its stand
// (those keep the object's normals and albedo beneath them).
void AddSpheres(const Scene& scene, cv::Mat* normal, cv::Mat* albedo, cv::Mat* mask) {
  for (int r = 0; r < scene.height; ++r) {
    for (int c = 0; c < scene.width; ++c) {
      for (const SphereSpec& s : scene.spheres) {
        if ((s.backdrop || s.stand) && BackdropOrStandTouches(s, c, r)) mask->at<uint8_t>(r, c) = 0;
        if (!SphereTouches(s, c, r)) continue;
        mask->at<uint8_t>(r, c) = 0;
        Eigen::Vector3d n;
        if (!SphereNormal(s, c, r, &n)) continue;
        normal->at<cv::Vec3f>(r, c) = cv::Vec3f(n.x(), n.y(), n.z());
        albedo->at<cv::Vec3f>(r, c) = cv::Vec3f(s.albedo.x(), s.albedo.y(), s.albedo.z());
      }
    }
  }
}
}  // namespace

TruthMaps MakeTruthMaps(const Scene& scene, const ObjectMaps& maps) {
  PosedMaps posed;
  PoseObject(scene, maps, 0, cv::Mat(), &posed);
  // Posed maps may share the object's buffers; copy them only when spheres are painted in.
  const bool paint = !scene.spheres.empty();
  TruthMaps truth{paint ? posed.normal.clone() : posed.normal,
                  paint ? posed.albedo.clone() : posed.albedo,
                  cv::Mat(scene.height, scene.width, CV_8U, cv::Scalar(255))};
  if (!posed.object.empty()) truth.mask.setTo(0, posed.object == 0);
  if (!posed.frame.empty()) truth.mask.setTo(0, posed.frame < 1);  // Partly black.
  if (paint) AddSpheres(scene, &truth.normal, &truth.albedo, &truth.mask);
  return truth;
}

std::vector<std::function<void()>> TruthMapWriters(const TruthMaps& truth,
                                                   const fs::path& truth_dir) {
  auto bgr = [](const cv::Mat& rgb) {
    cv::Mat out;
    cv::cvtColor(rgb, out, cv::COLOR_RGB2BGR);  // Channel 0 (x, red) lands in the file's R.
    return out;
  };
  return {
      [&truth, truth_dir, bgr] {
        WriteExrImage(truth_dir / "normals.exr", bgr(truth.normal), false);
      },
      [&truth, truth_dir, bgr] {
        cv::Mat png;
        bgr(truth.normal).convertTo(png, CV_8UC3, 127.5, 127.5);
        WriteImageAtomic(truth_dir / "normals.png", png);
      },
      [&truth, truth_dir, bgr] {
        cv::Mat png;
        bgr(truth.albedo).convertTo(png, CV_16UC3, 65535.0);
        WriteImageAtomic(truth_dir / "albedo.png", png);
      },
      [&truth, truth_dir] { WriteImageAtomic(truth_dir / "mask.png", truth.mask); },
  };
}

void WriteTurntableTruth(const Scene& scene, const std::vector<std::string>& image_names,
                         const fs::path& path) {
  const TurntableSpec& t = *scene.turntable;
  nlohmann::json j;
  j["format"] = "ptmkit-turntable-truth";
  j["format_version"] = 1;
  j["comment"] =
      "Object rotation about the view axis, counter-clockwise in the image (y up), per image; "
      "centre in pixels (x = column, y = row, top-left pixel centre at 0,0). "
      "light_in_object = R(-angle) light_in_camera.";
  j["center_px"] = {t.center_px.x(), t.center_px.y()};
  if (t.frame == TurntableSpec::Frame::kWhole)
    j["frame"] = "whole";
  else
    j["surround_radius_px"] = t.surround_radius_px;
  j["angles_deg"] = t.angles_deg;
  const bool riding = std::any_of(scene.spheres.begin(), scene.spheres.end(),
                                  [](const SphereSpec& s) { return s.on_table; });
  nlohmann::json images = nlohmann::json::array();
  for (size_t i = 0; i < image_names.size(); ++i) {
    nlohmann::json image = {{"name", image_names[i]}, {"turntable_deg", t.angles_deg[i]}};
    if (riding) {  // Where each sphere on the table is in this image.
      nlohmann::json spheres = nlohmann::json::array();
      const std::vector<SphereSpec> posed = SpheresAt(scene, t.angles_deg[i]);
      for (size_t k = 0; k < posed.size(); ++k)
        if (posed[k].on_table)
          spheres.push_back({{"index", k},
                             {"center_px", {posed[k].center_px.x(), posed[k].center_px.y()}},
                             {"radius_px", posed[k].radius_px}});
      image["spheres"] = spheres;
    }
    images.push_back(image);
  }
  j["images"] = images;
  WriteFileAtomic(path, j.dump(2) + "\n");
}

void WriteLampTruth(const Scene& scene, const std::vector<LampTruth>& lamps, const fs::path& path) {
  nlohmann::json j;
  j["format"] = "ptmkit-lamps-truth";
  j["format_version"] = 1;
  j["comment"] =
      "Per capture image: light_in_camera (the light set's direction, as in capture.json), "
      "position_px (near_lamp only: the lamp's position relative to the object-plane centre "
      "point center_px at height 0; x right, y UP, z toward the camera, pixels; = distance_px * "
      "light_in_camera) and power (the flash power multiplying the whole signal). Held-out "
      "images: distant lights, power 1.";
  j["center_px"] = {(scene.width - 1) / 2.0, (scene.height - 1) / 2.0};
  if (scene.near_lamp) j["distance_px"] = scene.near_lamp->distance_px;
  j["power_sigma"] = scene.flash ? scene.flash->power_sigma : 0.0;
  nlohmann::json images = nlohmann::json::array();
  for (const LampTruth& lamp : lamps) {
    const Eigen::Vector3d& l = lamp.light_in_camera;
    nlohmann::json image = {{"name", lamp.name}, {"light_in_camera", {l.x(), l.y(), l.z()}}};
    if (lamp.lamp_px)
      image["position_px"] = {lamp.lamp_px->x(), lamp.lamp_px->y(), lamp.lamp_px->z()};
    image["power"] = lamp.power;
    images.push_back(image);
  }
  j["images"] = images;
  WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace ptm::sim
