// Reading SCENE.json into a Scene: the top level, the surface, the albedo and the light sets.
// The optional effects are read in sim_scene_effects.cpp.
#include <limits>

#include "capture/base/error.h"
#include "capture/sim/json.h"
#include "capture/sim/scene.h"
#include "capture/sim/scene_parse.h"

namespace ptm::sim {
using nlohmann::json;

namespace {
constexpr int kMaxSide = 16384;      // Pixels per side.
constexpr double kMaxPixels = 64e6;  // Bounds the per-image buffers (~1.5 GB of floats).
constexpr int kMaxLights = 10000;

std::string Index(const std::string& place, size_t i) {
  return place + "[" + std::to_string(i) + "]";
}

NoiseSpec ReadNoise(JsonObject& o, const char* amplitude_key, double max_amplitude) {
  NoiseSpec n;
  n.amplitude = o.RequiredNumber(amplitude_key, 0, max_amplitude);
  n.scale_px = o.Number("scale_px", n.scale_px, 0.5, 1e6);
  n.octaves = o.Integer("octaves", n.octaves, 1, 12);
  o.Finish();
  return n;
}

std::vector<Eigen::Vector2d> ReadPolyline(JsonObject& o, const char* key) {
  const json* v = o.Child(key);
  if (!v) o.Fail(key, "missing");
  if (!v->is_array() || v->size() < 2) o.Fail(key, "must be an array of two or more [x, y] points");
  std::vector<Eigen::Vector2d> points;
  for (size_t i = 0; i < v->size(); ++i)
    points.push_back(ReadVector2((*v)[i], Index(o.Place(key), i), o.file(), -1e6, 1e6));
  return points;
}

Feature ReadFeature(const json& j, const std::string& place, const std::string& file) {
  JsonObject o(j, place, file);
  Feature f;
  std::string type = o.RequiredString("type", {"bump", "ridge", "groove", "plane", "grating"});
  if (type == "plane") {
    f.type = Feature::Type::kPlane;
    f.slope = o.Point("slope", -100, 100);
  } else if (type == "grating") {
    f.type = Feature::Type::kGrating;
    f.period_px = o.RequiredNumber("period_px", 2, 1e6);  // 2 px: the finest the grid can hold.
    f.height_px = o.RequiredNumber("height_px", -1e5, 1e5);
    f.angle_deg = o.Number("angle_deg", 0, -360, 360);
    f.phase_deg = o.Number("phase_deg", 0, -360, 360);
  } else if (type == "bump") {
    f.type = Feature::Type::kBump;
    f.center_px = o.Point("center_px", -1e6, 1e6);
    f.sigma_px = o.RequiredNumber("sigma_px", 0.5, 1e6);
    f.height_px = o.RequiredNumber("height_px", -1e5, 1e5);
  } else {
    f.type = Feature::Type::kRidge;
    f.points_px = ReadPolyline(o, "points_px");
    f.sigma_px = o.RequiredNumber("sigma_px", 0.5, 1e6);
    f.height_px = type == "ridge" ? o.RequiredNumber("height_px", -1e5, 1e5)
                                  : -o.RequiredNumber("depth_px", 0, 1e5);
  }
  o.Finish();
  return f;
}

SurfaceSpec ReadSurface(const json& j, const std::string& file) {
  JsonObject o(j, "surface", file);
  SurfaceSpec s;
  s.height_scale = o.Number("height_scale", 1, -1e4, 1e4);
  if (const json* features = o.Child("features")) {
    if (!features->is_array()) o.Fail("features", "must be an array");
    for (size_t i = 0; i < features->size(); ++i)
      s.features.push_back(ReadFeature((*features)[i], Index("surface.features", i), file));
  }
  if (const json* texture = o.Child("texture")) {
    JsonObject t(*texture, "surface.texture", file);
    s.texture = ReadNoise(t, "amplitude_px", 1e4);
  }
  o.Finish();
  return s;
}

void ReadCorners(JsonObject& o, Region& r) {
  r.min_px = o.Point("min_px", -1e6, 1e6);
  r.max_px = o.Point("max_px", -1e6, 1e6);
  if ((r.max_px.array() < r.min_px.array()).any())
    o.Fail("max_px", "must not be left of or above min_px");
}

// A checker covers the whole image unless given both corners of a rectangle to stay inside.
void ReadChecker(JsonObject& o, Region& r) {
  r.shape = Region::Shape::kChecker;
  r.cell_px = o.RequiredNumber("cell_px", 1, 1e6);  // 1 px: the soft edges do not overlap.
  r.angle_deg = o.Number("angle_deg", 0, -360, 360);
  if (o.Has("min_px") != o.Has("max_px"))
    o.Fail(o.Has("min_px") ? "max_px" : "min_px",
           "missing: a checker's bounds need both min_px and max_px (neither: the whole image)");
  r.bounded = o.Has("min_px");
  if (r.bounded) ReadCorners(o, r);
  if (!o.Has("color2")) o.Fail("color2", "missing (the colour of every other cell)");
  r.color2 = o.Color("color2", {}, 1);
}

Region ReadRegion(const json& j, const std::string& place, const std::string& file) {
  JsonObject o(j, place, file);
  Region r;
  std::string shape = o.RequiredString("shape", {"disc", "rect", "checker"});
  if (shape == "disc") {
    r.shape = Region::Shape::kDisc;
    r.center_px = o.Point("center_px", -1e6, 1e6);
    r.radius_px = o.RequiredNumber("radius_px", 0, 1e6);
  } else if (shape == "rect") {
    r.shape = Region::Shape::kRect;
    ReadCorners(o, r);
  } else {
    ReadChecker(o, r);
  }
  if (!o.Has("color")) o.Fail("color", "missing");
  r.color = o.Color("color", {}, 1);
  o.Finish();
  return r;
}

AlbedoSpec ReadAlbedo(const json& j, const std::string& file) {
  JsonObject o(j, "albedo", file);
  AlbedoSpec a;
  a.color = o.Color("color", a.color, 1);
  if (const json* regions = o.Child("regions")) {
    if (!regions->is_array()) o.Fail("regions", "must be an array");
    for (size_t i = 0; i < regions->size(); ++i)
      a.regions.push_back(ReadRegion((*regions)[i], Index("albedo.regions", i), file));
  }
  if (const json* noise = o.Child("noise")) {
    JsonObject n(*noise, "albedo.noise", file);
    a.noise = ReadNoise(n, "amplitude", 1);
  }
  o.Finish();
  return a;
}

void ReadElevationRange(JsonObject& o, LightSpec& s, double hi) {
  s.min_elevation_deg = o.Number("min_elevation_deg", s.min_elevation_deg, 0.5, hi);
  s.max_elevation_deg = o.Number("max_elevation_deg", s.max_elevation_deg, 0.5, hi);
  if (s.max_elevation_deg < s.min_elevation_deg)
    o.Fail("max_elevation_deg", "must not be below min_elevation_deg");
}

void ReadRings(JsonObject& o, LightSpec& s) {
  const json* rings = o.Child("rings");
  if (!rings || !rings->is_array() || rings->empty()) o.Fail("rings", "must be a non-empty array");
  for (size_t i = 0; i < rings->size(); ++i) {
    JsonObject r((*rings)[i], Index(o.Place("rings"), i), o.file());
    Ring ring;
    ring.elevation_deg = r.RequiredNumber("elevation_deg", 0.5, 90);
    ring.count = r.RequiredInteger("count", 1, kMaxLights);
    ring.azimuth_offset_deg = r.Number("azimuth_offset_deg", 0, -360, 360);
    r.Finish();
    s.rings.push_back(ring);
  }
}

void ReadDirections(JsonObject& o, LightSpec& s) {
  const json* list = o.Child("directions");
  if (!list || !list->is_array() || list->empty())
    o.Fail("directions", "must be a non-empty array");
  for (size_t i = 0; i < list->size(); ++i) {
    std::string place = Index(o.Place("directions"), i);
    Eigen::Vector3d d = ReadVector3((*list)[i], place, o.file());
    if (d.norm() < 1e-12) throw InputError(o.file(), place + ": zero-length direction");
    d.normalize();
    if (d.z() <= 0)
      throw InputError(o.file(), place + ": the light must be above the surface (z > 0)");
    s.directions.push_back(d);
  }
}
}  // namespace

LightSpec ReadLightSpec(const json& j, const std::string& place, const std::string& file) {
  JsonObject o(j, place, file);
  LightSpec s;
  std::string type = o.RequiredString("type", {"spiral", "rings", "arc", "list"});
  if (type == "spiral") {
    s.type = LightSpec::Type::kSpiral;
    s.count = o.RequiredInteger("count", 1, kMaxLights);
    ReadElevationRange(o, s, 90);
    s.azimuth_offset_deg = o.Number("azimuth_offset_deg", 0, -360, 360);
  } else if (type == "arc") {
    s.type = LightSpec::Type::kArc;
    s.count = o.RequiredInteger("count", 1, kMaxLights);
    s.min_elevation_deg = 10, s.max_elevation_deg = 170;
    ReadElevationRange(o, s, 179.5);
    s.azimuth_deg = o.Number("azimuth_deg", 0, -360, 360);
  } else if (type == "rings") {
    s.type = LightSpec::Type::kRings;
    ReadRings(o, s);
  } else {
    s.type = LightSpec::Type::kList;
    ReadDirections(o, s);
  }
  if (s.Count() > kMaxLights) o.Fail("type", "more than " + std::to_string(kMaxLights) + " lights");
  o.Finish();
  return s;
}

Scene ParseScene(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(source, std::string("not valid JSON: ") + e.what());
  }
  JsonObject o(j, "", source);
  o.RequiredString("format", {"ptmkit-scene"});
  int version = o.RequiredInteger("format_version", 1, std::numeric_limits<int>::max());
  if (version > kSceneFormatVersion)
    o.Fail("format_version", std::to_string(version) + " is newer than this ptm reads (1.." +
                                 std::to_string(kSceneFormatVersion) + ")");
  o.Child("description");  // Free text for people; ignored.
  Scene scene;
  scene.source = source;
  const json* image = o.Child("image");
  if (!image) o.Fail("image", "missing (give {\"width\": W, \"height\": H})");
  JsonObject im(*image, "image", source);
  scene.width = im.RequiredInteger("width", 1, kMaxSide);
  scene.height = im.RequiredInteger("height", 1, kMaxSide);
  im.Finish();
  if (static_cast<double>(scene.width) * scene.height > kMaxPixels)
    o.Fail("image", "more than 64 megapixels");
  scene.seed = o.Seed("seed", 1);
  const json* surface = o.Child("surface");
  scene.surface = surface ? ReadSurface(*surface, source) : SurfaceSpec{};
  const json* albedo = o.Child("albedo");
  scene.albedo = albedo ? ReadAlbedo(*albedo, source) : AlbedoSpec{};
  const json* lights = o.Child("lights");
  if (!lights) o.Fail("lights", "missing");
  scene.lights = ReadLightSpec(*lights, "lights", source);
  if (const json* heldout = o.Child("heldout_lights"))
    scene.heldout_lights = ReadLightSpec(*heldout, "heldout_lights", source);
  ReadEffects(o, scene);
  o.Finish();
  return scene;
}

}  // namespace ptm::sim
