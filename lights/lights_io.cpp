#include "lights/lights_io.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/base/error.h"
#include "capture/base/json_file.h"
#include "lights/sphere_model.h"

namespace ptm {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

constexpr const char* kFormatName = "ptmkit-lights";

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json Vec(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }
json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string RelativeTo(const fs::path& path, const fs::path& dir) {
  const fs::path p = fs::absolute(path).lexically_normal();
  const fs::path rel = p.lexically_relative(fs::absolute(dir).lexically_normal());
  return rel.empty() ? p.generic_string() : rel.generic_string();
}

json SpheresJson(const LightsResult& r) {
  json spheres = json::array();
  for (const SphereFit& s : r.spheres) {
    spheres.push_back({{"center_px", {s.geom.x(), s.geom.y()}},
                       {"radius_px", s.geom.z()},
                       {"sigma_px", Vec(s.geom_sigma)},
                       {"closed_form",
                        {{"center_px", {s.geom_closed.x(), s.geom_closed.y()}},
                         {"radius_px", s.geom_closed.z()}}},
                       {"source", s.from_hint ? "hint" : "detected"},
                       {"outline",
                        {{"points", s.edge_points},
                         {"rays", s.edge_rays},
                         {"rms_px", s.edge_rms_px},
                         {"composite", s.composite},
                         {"blur_px", s.blur_px}}},
                       {"circle", s.hint_stands ? "hint" : "rim"},
                       {"circle_note", s.circle_note},
                       {"crop_px", {s.crop.x, s.crop.y, s.crop.width, s.crop.height}},
                       {"confidence", s.confidence},
                       {"trust_px", s.trust_px},
                       {"at_trust_edge", s.at_trust_edge},
                       {"suspect", s.suspect}});
    if (s.suspect) spheres.back()["reason"] = s.reason;
    if (s.from_hint)
      spheres.back()["hint"] = {{"center_px", {s.hint.x(), s.hint.y()}}, {"radius_px", s.hint.z()}};
    if (s.rim.z() > 0)
      spheres.back()["rim"] = {{"center_px", {s.rim.x(), s.rim.y()}}, {"radius_px", s.rim.z()}};
  }
  return spheres;
}

json SphereLightJson(const SphereLight& l) {
  json j{{"status", ToString(l.status)}, {"blobs", l.blobs}};
  if (!l.reason.empty()) j["reason"] = l.reason;
  if (l.by_hand) j["by_hand"] = true;
  if (!l.has_direction) return j;
  j["direction"] = Vec(l.direction);
  j["direction_closed_form"] = Vec(l.direction_closed);
  j["uncertainty_deg"] = Number(l.uncertainty_deg);
  j["highlight_px"] = Vec(l.highlight_px);
  j["centroid_px"] = Vec(l.centroid_px);
  j["peak"] = l.peak;
  j["saturated_px"] = l.saturated_px;
  return j;
}

json ImagesJson(const LightsResult& r, const Capture& capture, const fs::path& out_dir) {
  json images = json::array();
  const bool manual = capture.kind == CaptureKind::kManual;
  for (const ImageLight& im : r.images) {
    json j{{"path", RelativeTo(im.path, out_dir)}, {"status", ToString(im.status)}};
    if (!im.reason.empty()) j["reason"] = im.reason;
    if (im.by_hand) j["by_hand"] = true;
    if (im.has_direction) {
      j["light_in_camera"] = Vec(im.light_in_camera);
      if (manual) j["light_in_object"] = Vec(im.light_in_camera);
      j["uncertainty_deg"] = Number(im.uncertainty_deg);
    }
    if (r.spheres.size() > 1) j["parallax_deg"] = im.parallax_deg;
    if (im.position) j["position"] = Vec(*im.position), j["position_rms"] = im.position_rms;
    json spheres = json::array();
    for (const SphereLight& l : im.spheres) spheres.push_back(SphereLightJson(l));
    j["spheres"] = spheres;
    images.push_back(j);
  }
  return images;
}

json SummaryJson(const LightsSummary& s) {
  return {{"images", s.images},
          {"spheres", s.spheres},
          {"ok", s.ok},
          {"shadowed", s.shadowed},
          {"no_highlight", s.no_highlight},
          {"ambiguous", s.ambiguous},
          {"suspect", s.suspect},
          {"by_hand", s.by_hand},
          {"dropped", s.dropped},
          {"written", s.written},
          {"positions", s.positions},
          {"refined", s.refined},
          {"refine_report", s.refine_report},
          {"encoding", s.encoding},
          {"clip_level",
           {{"code", std::isfinite(s.clip_level) ? json(s.clip_level) : json(nullptr)},
            {"levels_below_full_scale", s.clip_depth_levels},
            {"note", s.clip_note}}},
          {"mean_uncertainty_deg", s.mean_uncertainty_deg},
          {"max_uncertainty_deg", s.max_uncertainty_deg},
          {"mean_refine_change_deg", s.mean_refine_change_deg},
          {"max_refine_change_deg", s.max_refine_change_deg},
          {"seconds",
           {{"decode_summed", s.seconds_decode},
            {"highlight_finding_per_image_ms", s.seconds_per_image_ms},
            {"detect", s.seconds_detect},
            {"outline", s.seconds_outline},
            {"highlights", s.seconds_highlights},
            {"refine", s.seconds_refine},
            {"covariance", s.seconds_covariance},
            {"write", s.seconds_write},
            {"total", s.seconds_total}}},
          {"warnings", s.warnings}};
}

json OptionsJson(const LightsOptions& o) {
  json regions = json::array();
  for (const cv::Rect& r : o.regions) regions.push_back({r.x, r.y, r.width, r.height});
  json spheres = json::array();
  for (const Eigen::Vector3d& g : o.spheres) spheres.push_back({g.x(), g.y(), g.z()});
  return {{"spheres", spheres},
          {"hint_tolerance_px", o.hint_tolerance_px},
          {"hint_tolerance_fraction", o.hint_tolerance_fraction},
          {"rim_blur_px", o.rim_blur_px},
          {"drop", o.drop},
          {"min_ok_fraction", o.min_ok_fraction},
          {"allow_behind", o.allow_behind},
          {"detect", o.detect},
          {"regions", regions},
          {"max_spheres", o.max_spheres},
          {"min_radius_px", o.min_radius_px},
          {"max_radius_px", o.max_radius_px},
          {"detect_images", o.detect_images},
          {"min_highlight_fraction", o.min_highlight_fraction},
          {"min_highlight_contrast", o.min_highlight_contrast},
          {"max_highlight_area", o.max_highlight_area},
          {"ambiguous_ratio", o.ambiguous_ratio},
          {"shadowed_ratio", o.shadowed_ratio},
          {"refine", o.refine},
          {"loss", o.loss},
          {"loss_scale", o.loss_scale},
          {"supersample", o.supersample},
          {"max_iterations", o.max_iterations},
          {"keep_flagged", o.keep_flagged},
          {"min_parallax_deg", o.min_parallax_deg}};
}

Eigen::Vector3d ReadVec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": expected [x, y, z]");
  const Eigen::Vector3d v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite()) throw InputError(where + ": not finite");
  return v;
}

}  // namespace

json LightsJson(const LightsResult& result, const Capture& capture, const fs::path& capture_path,
                const fs::path& out_dir, const LightsOptions& options) {
  json camera{{"model", result.focal_length_px > 0 ? "perspective" : "orthographic"}};
  if (result.focal_length_px > 0) camera["focal_length_px"] = result.focal_length_px;
  return {{"format", kFormatName},
          {"format_version", kLightsFormatVersion},
          {"capture", RelativeTo(capture_path, out_dir)},
          {"kind", ToString(capture.kind)},
          {"camera", camera},
          {"frames",
           "directions: x right, y up the image, z toward the camera; light_in_camera is "
           "where the lamp was; light_in_object (manual captures only) is the same vector"},
          {"position_units",
           result.focal_length_px > 0
               ? "sphere radii; camera at the origin looking along -z"
               : "pixels; origin at the image centre in the plane of the sphere centres"},
          {"image_size", {result.image_size.width, result.image_size.height}},
          {"spheres", SpheresJson(result)},
          {"images", ImagesJson(result, capture, out_dir)},
          {"summary", SummaryJson(result.summary)},
          {"options", OptionsJson(options)}};
}

LightsFile ReadLightsJson(const fs::path& path) {
  const std::string src = path.string();
  const json j = ReadVersionedJson(path, kFormatName, kLightsFormatVersion, "lights file");
  LightsFile file;
  if (j.contains("spheres") && j["spheres"].is_array())
    file.spheres = static_cast<int>(j["spheres"].size());
  if (!j.contains("images") || !j["images"].is_array())
    throw InputError(src, "needs an \"images\" array");
  for (size_t i = 0; i < j["images"].size(); ++i) {
    const json& ji = j["images"][i];
    const std::string where = src + ": images[" + std::to_string(i) + "]";
    LightsFileImage im;
    if (!ji.is_object() || (ji.contains("path") && !ji["path"].is_string()))
      throw InputError(where + ": must be an object with a \"path\" string");
    im.path = ji.value("path", "");
    if (!ji.contains("status") || !ji["status"].is_string() ||
        !ParseLightStatus(ji["status"].get<std::string>(), &im.status))
      throw InputError(where +
                       ": \"status\" must be ok, shadowed, no-highlight, ambiguous or suspect");
    im.reason =
        ji.contains("reason") && ji["reason"].is_string() ? ji["reason"].get<std::string>() : "";
    if (ji.contains("light_in_camera"))
      im.light_in_camera = ReadVec3(ji["light_in_camera"], where + ".light_in_camera");
    if (ji.contains("position")) im.position = ReadVec3(ji["position"], where + ".position");
    const json u = ji.value("uncertainty_deg", json(nullptr));
    im.uncertainty_deg = u.is_number() ? u.get<double>() : std::nan("");
    file.images.push_back(im);
  }
  return file;
}

namespace {
// A triangulated lamp in the manifest's frame (docs/formats.md): pixels of the object plane,
// which is taken to be the plane of the spheres' centres.
std::optional<Eigen::Vector3d> PositionInPlanePixels(const LightsResult& result,
                                                     const ImageLight& im) {
  if (!im.position) return std::nullopt;
  if (result.focal_length_px <= 0) return im.position;  // Already pixels of the plane (lights.h).
  // Perspective: sphere radii from the camera. The plane is the one through the spheres'
  // centres, facing the camera at their mean depth Z, where one radius spans f / Z pixels;
  // its point on the optical axis (the principal point: the image centre) is the origin.
  lights::CameraModel camera;
  camera.focal_px = result.focal_length_px;
  camera.principal_px =
      Eigen::Vector2d((result.image_size.width - 1) / 2.0, (result.image_size.height - 1) / 2.0);
  double depth = 0;
  for (const SphereFit& s : result.spheres)
    depth += -lights::SphereCentre3d<double>(camera, s.geom.data()).z();
  depth /= std::max<size_t>(1, result.spheres.size());
  if (!(depth > 0)) return std::nullopt;
  const Eigen::Vector3d p =
      (*im.position - Eigen::Vector3d(0, 0, -depth)) * (camera.focal_px / depth);
  return p.z() > 0 ? std::optional<Eigen::Vector3d>(p) : std::nullopt;
}
}  // namespace

Capture CaptureWithLights(const Capture& capture, const LightsResult& result, bool keep_flagged,
                          std::vector<std::string>* dropped) {
  Capture out = capture;
  out.images.clear();
  for (size_t i = 0; i < capture.images.size(); ++i) {
    const ImageLight& im = result.images[i];
    const bool write = im.has_direction && (im.status == LightStatus::kOk || keep_flagged);
    if (!write) {
      dropped->push_back(capture.images[i].path.filename().string() + " (" + ToString(im.status) +
                         (im.reason.empty() ? "" : ": " + im.reason) + ")");
      continue;
    }
    CaptureImage ci = capture.images[i];
    ci.light_in_camera = im.light_in_camera;
    // A triangulated lamp replaces any position the input had; a light by hand keeps its own.
    if (!im.by_hand || im.position) ci.light_position_in_camera = PositionInPlanePixels(result, im);
    if (capture.kind == CaptureKind::kManual) {
      ci.light_in_object = im.light_in_camera;
      ci.light_position_in_object = ci.light_position_in_camera;
    } else {
      ci.light_in_object.reset();
      ci.light_position_in_object.reset();
    }
    out.images.push_back(ci);
  }
  out.spheres.clear();
  for (const SphereFit& s : result.spheres) out.spheres.push_back({s.geom.head<2>(), s.geom.z()});
  out.notes =
      capture.notes.empty() ? "lights by ptm lights" : capture.notes + "; lights by ptm lights";
  return out;
}

std::vector<LpEntry> LpEntries(const Capture& capture, const fs::path& lp_dir) {
  std::vector<LpEntry> entries;
  for (const CaptureImage& im : capture.images) {
    std::string name = RelativeTo(im.path, lp_dir);
    if (ResolveLpImage(name, lp_dir).empty()) name = fs::absolute(im.path).generic_string();
    entries.push_back({name, im.light_in_camera.value_or(Eigen::Vector3d::UnitZ())});
  }
  return entries;
}

}  // namespace ptm
