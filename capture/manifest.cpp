#include "capture/manifest.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/json_file.h"

namespace ptm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr const char* kFormatName = "ptmkit-capture";

Eigen::Vector3d ReadDirection(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": a light must be an array of three numbers");
  Eigen::Vector3d d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  double n = d.norm();
  if (!std::isfinite(n) || n < 1e-12) throw InputError(where + ": light is zero or not finite");
  return std::abs(n - 1.0) > 1e-14 ? Eigen::Vector3d(d / n) : d;  // Unit vectors kept bit for bit.
}

// A lamp position, read in pixels (millimetres divided by the pixel size).
Eigen::Vector3d ReadPosition(const json& j, double px_per_unit, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": a light position must be an array of three numbers");
  const Eigen::Vector3d p = Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()) * px_per_unit;
  if (!p.allFinite()) throw InputError(where + ": light position is not finite");
  if (!(p.z() > 0)) throw InputError(where + ": a lamp must be in front of the object plane (z > 0)");
  return p;
}

json WriteDirection(const Eigen::Vector3d& d) { return json::array({d.x(), d.y(), d.z()}); }

// A path relative to `base` (the manifest's folder) as read; absolute once read.
fs::path ResolvePath(const fs::path& p, const fs::path& base) {
  return p.is_absolute() ? p : (base / p).lexically_normal();
}

// Written relative to the manifest's folder when it lies inside it, else absolute.
std::string RelativePath(const fs::path& path, const fs::path& base) {
  const fs::path p = fs::absolute(path).lexically_normal();
  const fs::path rel = p.lexically_relative(base);
  return (!rel.empty() && *rel.begin() != "..") ? rel.generic_string() : p.generic_string();
}

// An optional string member; InputError when present but not a string.
std::string ReadOptionalString(const json& j, const char* key, const std::string& fallback,
                               const std::string& where) {
  if (!j.contains(key) || j[key].is_null()) return fallback;
  if (!j[key].is_string()) throw InputError(where + ": '" + key + "' must be a string");
  return j[key].get<std::string>();
}

std::optional<double> ReadOptionalNumber(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  if (!j[key].is_number()) throw InputError(where + ": '" + key + "' must be a number");
  double v = j[key].get<double>();
  if (!std::isfinite(v)) throw InputError(where + ": '" + key + "' is not finite");
  return v;
}
}  // namespace

std::string ToString(CaptureKind kind) {
  return kind == CaptureKind::kTurntable ? "turntable" : "manual";
}

std::vector<Eigen::Vector3d> Capture::LightsInObject(const std::string& source) const {
  std::vector<Eigen::Vector3d> lights;
  for (const CaptureImage& image : images) {
    if (image.light_in_object) {
      lights.push_back(*image.light_in_object);
    } else if (image.light_position_in_object) {
      lights.push_back(image.light_position_in_object->normalized());
    } else if (kind == CaptureKind::kManual && image.light_in_camera) {
      lights.push_back(*image.light_in_camera);
    } else if (kind == CaptureKind::kManual && image.light_position_in_camera) {
      lights.push_back(image.light_position_in_camera->normalized());
    } else if (kind == CaptureKind::kTurntable && image.light_in_camera) {
      throw InputError(source, "turntable capture has no light_in_object for " +
                                   image.path.filename().string() +
                                   ": run `ptm register` first");
    } else {
      throw InputError(source, "no light direction for " + image.path.filename().string() +
                                   ": give an .lp file or run `ptm lights`");
    }
  }
  return lights;
}

std::vector<std::optional<Eigen::Vector3d>> Capture::LightPositionsInObject(const std::string& source) const {
  std::vector<std::optional<Eigen::Vector3d>> positions;
  for (const CaptureImage& image : images) {
    if (image.light_position_in_object) positions.push_back(image.light_position_in_object);
    else if (kind == CaptureKind::kManual) positions.push_back(image.light_position_in_camera);
    else if (image.light_position_in_camera)
      throw InputError(source, "turntable capture has no light_position_in_object for " +
                                   image.path.filename().string() + ": run `ptm register` first");
    else positions.push_back(std::nullopt);
  }
  return positions;
}

bool Capture::HasLightPositions() const {
  for (const CaptureImage& image : images)
    if (image.light_position_in_camera || image.light_position_in_object) return true;
  return false;
}

bool Capture::HasValidMasks() const {
  if (!valid_mask.empty()) return true;
  for (const CaptureImage& image : images)
    if (!image.valid_mask.empty()) return true;
  return false;
}

fs::path Capture::ValidMaskOf(size_t i) const {
  return images.at(i).valid_mask.empty() ? valid_mask : images[i].valid_mask;
}

Capture ReadCapture(const fs::path& path) {
  const json j = ReadVersionedJson(path, kFormatName, kCaptureFormatVersion, "capture manifest");
  const std::string src = path.string();
  Capture capture;
  std::string kind = ReadOptionalString(j, "kind", "manual", src);
  if (kind == "manual") capture.kind = CaptureKind::kManual;
  else if (kind == "turntable") capture.kind = CaptureKind::kTurntable;
  else throw InputError(src, "unknown kind '" + kind + "' (manual or turntable)");
  if (!j.contains("images") || !j["images"].is_array() || j["images"].empty())
    throw InputError(src, "\"images\" must be a non-empty array");
  fs::path base = path.parent_path();
  capture.pixel_size_mm = ReadOptionalNumber(j, "pixel_size_mm", src);
  if (capture.pixel_size_mm && !(*capture.pixel_size_mm > 0))
    throw InputError(src, "\"pixel_size_mm\" must be positive");
  const std::string units = ReadOptionalString(j, "position_units", "px", src);
  if (units != "px" && units != "mm") throw InputError(src, "\"position_units\" must be \"px\" or \"mm\"");
  if (units == "mm" && !capture.pixel_size_mm)
    throw InputError(src, "positions in millimetres need \"pixel_size_mm\" (the size of a pixel on the object)");
  const double px_per_unit = units == "mm" ? 1 / *capture.pixel_size_mm : 1.0;
  int index = 0;
  for (const json& ji : j["images"]) {
    std::string where = src + ": images[" + std::to_string(index++) + "]";
    if (!ji.is_object() || !ji.contains("path") || !ji["path"].is_string() ||
        ji["path"].get<std::string>().empty())
      throw InputError(where + ": needs a \"path\" string");
    CaptureImage image;
    image.path = ResolvePath(ji["path"].get<std::string>(), base);
    const std::string mask = ReadOptionalString(ji, "valid_mask", "", where);
    if (!mask.empty()) image.valid_mask = ResolvePath(mask, base);
    if (ji.contains("light_in_camera") && !ji["light_in_camera"].is_null())
      image.light_in_camera = ReadDirection(ji["light_in_camera"], where + ".light_in_camera");
    if (ji.contains("light_in_object") && !ji["light_in_object"].is_null())
      image.light_in_object = ReadDirection(ji["light_in_object"], where + ".light_in_object");
    if (ji.contains("light_position_in_camera") && !ji["light_position_in_camera"].is_null())
      image.light_position_in_camera =
          ReadPosition(ji["light_position_in_camera"], px_per_unit, where + ".light_position_in_camera");
    if (ji.contains("light_position_in_object") && !ji["light_position_in_object"].is_null())
      image.light_position_in_object =
          ReadPosition(ji["light_position_in_object"], px_per_unit, where + ".light_position_in_object");
    image.light_power = ReadOptionalNumber(ji, "light_power", where);
    if (image.light_power && !(*image.light_power > 0)) throw InputError(where + ": \"light_power\" must be positive");
    image.turntable_deg = ReadOptionalNumber(ji, "turntable_deg", where);
    image.arc_elevation_deg = ReadOptionalNumber(ji, "arc_elevation_deg", where);
    if (ji.contains("highlight_px") && !ji["highlight_px"].is_null()) {
      const json& h = ji["highlight_px"];
      if (!h.is_array() || h.size() != 2 || !h[0].is_number() || !h[1].is_number())
        throw InputError(where + ": \"highlight_px\" must be [x, y] in pixels");
      image.highlight_px = Eigen::Vector2d(h[0].get<double>(), h[1].get<double>());
      if (!image.highlight_px->allFinite()) throw InputError(where + ": \"highlight_px\" is not finite");
    }
    if (ji.contains("light_by_hand") && !ji["light_by_hand"].is_null()) {
      if (!ji["light_by_hand"].is_boolean())
        throw InputError(where + ": \"light_by_hand\" must be true or false");
      image.light_by_hand = ji["light_by_hand"].get<bool>();
      if (image.light_by_hand && !image.light_in_camera)
        throw InputError(where + ": \"light_by_hand\" needs a \"light_in_camera\"");
    }
    capture.images.push_back(std::move(image));
  }
  if (j.contains("spheres") && j["spheres"].is_array()) {
    for (const json& js : j["spheres"]) {
      SphereHint hint;
      if (!js.is_object() || !js.contains("center_px") || !js["center_px"].is_array() ||
          js["center_px"].size() != 2 || !js["center_px"][0].is_number() ||
          !js["center_px"][1].is_number() || !js.contains("radius_px") ||
          !js["radius_px"].is_number())
        throw InputError(src, "a sphere hint needs \"center_px\": [x, y] and \"radius_px\"");
      hint.center_px = {js["center_px"][0].get<double>(), js["center_px"][1].get<double>()};
      hint.radius_px = js["radius_px"].get<double>();
      if (!hint.center_px.allFinite() || !std::isfinite(hint.radius_px) || !(hint.radius_px > 0))
        throw InputError(src, "a sphere hint needs a finite centre and a positive, finite radius");
      capture.spheres.push_back(hint);
    }
  }
  capture.focal_length_px = ReadOptionalNumber(j, "focal_length_px", src);
  capture.notes = ReadOptionalString(j, "notes", "", src);
  const std::string mask = ReadOptionalString(j, "valid_mask", "", src);
  if (!mask.empty()) capture.valid_mask = ResolvePath(mask, base);
  const std::string encoding = ReadOptionalString(j, "encoding", "", src);
  if (!encoding.empty()) {
    Encoding e;
    if (!ParseEncoding(encoding, &e))
      throw InputError(src, "\"encoding\" must be \"srgb\", \"linear\" or \"gamma G\", not '" + encoding + "'");
    e.source = ReadOptionalString(j, "encoding_source", "stated", src);
    capture.encoding = e;
  }
  return capture;
}

void WriteCapture(const fs::path& path, const Capture& capture) {
  json j;
  j["format"] = kFormatName;
  j["format_version"] = kCaptureFormatVersion;
  j["kind"] = ToString(capture.kind);
  json images = json::array();
  fs::path base = fs::absolute(path).parent_path();
  for (const CaptureImage& image : capture.images) {
    json ji;
    ji["path"] = RelativePath(image.path, base);
    if (!image.valid_mask.empty()) ji["valid_mask"] = RelativePath(image.valid_mask, base);
    if (image.light_in_camera) ji["light_in_camera"] = WriteDirection(*image.light_in_camera);
    if (image.light_in_object) ji["light_in_object"] = WriteDirection(*image.light_in_object);
    if (image.light_position_in_camera) ji["light_position_in_camera"] = WriteDirection(*image.light_position_in_camera);
    if (image.light_position_in_object) ji["light_position_in_object"] = WriteDirection(*image.light_position_in_object);
    if (image.light_power) ji["light_power"] = *image.light_power;
    if (image.turntable_deg) ji["turntable_deg"] = *image.turntable_deg;
    if (image.arc_elevation_deg) ji["arc_elevation_deg"] = *image.arc_elevation_deg;
    if (image.highlight_px) ji["highlight_px"] = {image.highlight_px->x(), image.highlight_px->y()};
    if (image.light_by_hand) ji["light_by_hand"] = true;
    images.push_back(ji);
  }
  j["images"] = images;
  if (!capture.spheres.empty()) {
    json spheres = json::array();
    for (const SphereHint& s : capture.spheres)
      spheres.push_back({{"center_px", {s.center_px.x(), s.center_px.y()}}, {"radius_px", s.radius_px}});
    j["spheres"] = spheres;
  }
  if (capture.focal_length_px) j["focal_length_px"] = *capture.focal_length_px;
  if (capture.HasLightPositions()) j["position_units"] = "px";
  if (capture.pixel_size_mm) j["pixel_size_mm"] = *capture.pixel_size_mm;
  if (!capture.notes.empty()) j["notes"] = capture.notes;
  if (capture.encoding) {
    j["encoding"] = capture.encoding->Name();
    if (!capture.encoding->source.empty()) j["encoding_source"] = capture.encoding->source;
  }
  if (!capture.valid_mask.empty()) j["valid_mask"] = RelativePath(capture.valid_mask, base);
  WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace ptm
