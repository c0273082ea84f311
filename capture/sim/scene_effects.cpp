// Reading the optional effects and the output format of a scene; naming the passes that run.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>

#include "capture/base/error.h"
#include "capture/sim/random.h"
#include "capture/sim/scene_parse.h"

namespace ptm::sim {
using nlohmann::json;

namespace {
const json kEmptyObject = json::object();

// An effect is named by an object of its settings; `true` means all defaults, `false` or absence
// means the pass does not run. Returns nullptr when it does not run.
const json* EffectObject(JsonObject& top, const char* key) {
  const json* v = top.Child(key);
  if (!v || (v->is_boolean() && !v->get<bool>())) return nullptr;
  if (v->is_boolean()) return &kEmptyObject;
  if (!v->is_object()) top.Fail(key, "must be an object of settings, true or false");
  return v;
}

constexpr uint64_t kTurntableStream = 0x7475726Eull;  // "turn"

// Exactly one of the four forms. random_deg draws image i's angle from the seed and i alone, so
// the angles do not follow the light order (a spiral's elevation) and adding images keeps the
// earlier ones.
std::vector<double> TurntableAngles(JsonObject& o, int count, uint64_t seed) {
  const auto forms = {"angles_deg", "max_deg", "step_deg", "random_deg"};
  int given = 0;
  for (const char* key : forms) {
    o.Child(key);  // Marks it known.
    given += o.Has(key);
  }
  if (given != 1)
    o.Fail("angles_deg", "give exactly one of angles_deg, max_deg, step_deg and random_deg");
  std::vector<double> angles(count, 0.0);
  if (o.Has("angles_deg")) {
    angles = o.Numbers("angles_deg", -3600, 3600);
    if (static_cast<int>(angles.size()) != count)
      o.Fail("angles_deg", "has " + std::to_string(angles.size()) + " angles for " +
                               std::to_string(count) + " lights (one per image)");
    if (angles[0] != 0)
      o.Fail("angles_deg", "the first image is the reference pose: its angle must be 0");
  } else if (o.Has("max_deg")) {
    double max_deg = o.RequiredNumber("max_deg", -3600, 3600);
    for (int i = 1; i < count; ++i) angles[i] = max_deg * i / (count - 1);
  } else if (o.Has("step_deg")) {
    double step = o.RequiredNumber("step_deg", -360, 360);
    for (int i = 0; i < count; ++i) angles[i] = step * i;
  } else {
    const double spread = o.RequiredNumber("random_deg", 0, 180);
    const uint64_t stream = Hash(seed, kTurntableStream);
    for (int i = 1; i < count; ++i)  // Image 0 stays the reference pose.
      angles[i] = spread * HashToSigned(Hash(stream, static_cast<uint64_t>(i)));
  }
  return angles;
}

// "frame": "disc" turns a disc inside a static surround; "whole" turns the whole image, and
// what comes in from beyond its edges is black, so the surround's keys are errors there.
TurntableSpec ReadTurntable(const json& j, const Scene& scene) {
  JsonObject o(j, "turntable", scene.source);
  TurntableSpec t;
  const Eigen::Vector2d middle((scene.width - 1) / 2.0, (scene.height - 1) / 2.0);
  t.center_px = o.Point("center_px", middle, -1e6, 1e6);
  t.angles_deg = TurntableAngles(o, scene.lights.Count(), scene.seed);
  if (o.String("frame", "disc", {"disc", "whole"}) == "whole") {
    for (const char* key : {"surround_radius_px", "surround_albedo"})
      if (o.Has(key))
        o.Fail(key,
               "is not used with \"frame\": \"whole\" (the whole image turns; beyond it "
               "is black)");
    t.frame = TurntableSpec::Frame::kWhole;
    t.surround_albedo = Eigen::Vector3d::Zero();
    o.Finish();
    return t;
  }
  const Eigen::Vector2d c = t.center_px;
  double fits =
      std::min({c.x() + 0.5, c.y() + 0.5, scene.width - 0.5 - c.x(), scene.height - 0.5 - c.y()});
  t.surround_radius_px = o.Number("surround_radius_px", fits, 0, 1e6);
  if (t.surround_radius_px <= 0)
    o.Fail("surround_radius_px", "is zero: put center_px inside the image or give a radius");
  t.surround_albedo = o.Color("surround_albedo", t.surround_albedo, 1);
  o.Finish();
  return t;
}

// A sphere option that may be an object of settings or true (all defaults); nullptr when absent
// or false.
const json* OptionObject(JsonObject& o, const char* key) {
  const json* v = o.Child(key);
  if (!v || (v->is_boolean() && !v->get<bool>())) return nullptr;
  if (v->is_boolean()) return &kEmptyObject;
  if (!v->is_object()) o.Fail(key, "must be an object of settings, true or false");
  return v;
}

// The material's own keys; the other material's keys are errors rather than silently unused.
void ReadMaterial(JsonObject& o, SphereSpec& s) {
  const bool chrome = o.String("material", "glossy", {"glossy", "chrome"}) == "chrome";
  const auto refuse = [&o](std::initializer_list<const char*> keys, const char* material) {
    for (const char* key : keys)
      if (o.Has(key))
        o.Fail(key, std::string("is not used by ") + material + " spheres (see \"material\")");
  };
  if (chrome) {
    refuse({"albedo", "strength", "exponent"}, "chrome");
    s.material = SphereMaterial::kChrome;
    s.albedo = Eigen::Vector3d::Zero();  // All of its light is reflected: no diffuse part.
    s.reflectance = o.Number("reflectance", s.reflectance, 0, 1);
    s.lamp_radius_deg = o.Number("lamp_radius_deg", s.lamp_radius_deg, 0.05, 45);
    s.lamp_radiance = o.Number("lamp_radiance", s.lamp_radiance, 0, 1e6);
  } else {
    refuse({"reflectance", "lamp_radius_deg", "lamp_radiance"}, "glossy");
    s.albedo = o.Color("albedo", s.albedo, 1);
    s.strength = o.Number("strength", s.strength, 0, 1e3);
    s.exponent = o.Number("exponent", s.exponent, 1, 1e7);
  }
}

void ReadBackdropAndStand(JsonObject& o, SphereSpec& s) {
  if (const json* j = OptionObject(o, "backdrop")) {
    JsonObject b(*j, o.Place("backdrop"), o.file());
    BackdropSpec d;
    d.radius_px = b.Number("radius_px", 1.5 * s.radius_px, 0, 1e6);
    if (d.radius_px < s.radius_px)
      b.Fail("radius_px",
             "must be at least the sphere's radius_px (" + std::to_string(s.radius_px) + ")");
    d.color = b.Color("color", d.color, 1);
    if (b.Has("table_y_px")) d.table_y_px = b.RequiredNumber("table_y_px", -1e6, 1e6);
    d.table_color = b.Color("table_color", d.table_color, 1);
    if (b.Has("table_color") && !d.table_y_px) b.Fail("table_color", "needs table_y_px");
    b.Finish();
    s.backdrop = d;
  }
  if (const json* j = OptionObject(o, "stand")) {
    JsonObject t(*j, o.Place("stand"), o.file());
    StandSpec st;
    st.width_px = t.Number("width_px", s.radius_px / 3, 0.5, 1e6);
    st.top_px = t.Number("top_px", 0.8 * s.radius_px, -1e6, 1e6);
    st.length_px = t.Number("length_px", 0, 0, 1e6);
    st.color = t.Color("color", st.color, 1);
    t.Finish();
    s.stand = st;
  }
}

// Radii from 2 px up; the disc may be cut by the image border (a ball in a corner), but its
// centre must be inside so that a detector can see the middle of it.
SphereSpec ReadSphere(const json& j, const std::string& place, const Scene& scene) {
  JsonObject o(j, place, scene.source);
  SphereSpec s;
  s.center_px = o.Point("center_px", -1e6, 1e6);
  s.radius_px = o.RequiredNumber("radius_px", 2, 1e6);
  ReadMaterial(o, s);
  ReadBackdropAndStand(o, s);
  // A ball on the table moves from image to image: no fixed hint, no backdrop or stand (both
  // are drawn upright in the camera frame). Whether there is a table is checked with it.
  s.on_table = o.Bool("on_table", false);
  if (s.on_table) {
    if (s.backdrop) o.Fail("backdrop", "is not used by a sphere with \"on_table\": true");
    if (s.stand) o.Fail("stand", "is not used by a sphere with \"on_table\": true");
    if (o.Bool("hint", false))
      o.Fail("hint",
             "must not be true with \"on_table\": true (the ball moves; its centre per "
             "image is in truth/turntable.json)");
  }
  s.hint = o.Bool("hint", !s.on_table);
  o.Finish();
  if (s.center_px.x() < 0 || s.center_px.y() < 0 || s.center_px.x() > scene.width - 1 ||
      s.center_px.y() > scene.height - 1)
    throw InputError(scene.source, place + ".center_px: must lie inside the image");
  return s;
}

Eigen::Vector3d ReadDirection(JsonObject& o, const char* key) {
  const json* v = o.Child(key);
  if (!v) o.Fail(key, "missing");
  const Eigen::Vector3d d = ReadVector3(*v, o.Place(key), o.file());
  if (d.norm() < 1e-12) o.Fail(key, "zero-length direction");
  return d.normalized();
}

// Chrome spheres reflect it; without one it would do nothing, which is a mistake in the scene.
EnvironmentSpec ReadEnvironment(const json& j, const Scene& scene) {
  JsonObject o(j, "environment", scene.source);
  EnvironmentSpec e;
  e.room_color = o.Color("room_color", e.room_color, 1e3);
  e.room_gradient = o.Number("room_gradient", e.room_gradient, 0, 1);
  if (const json* windows = o.Child("windows")) {
    if (!windows->is_array()) o.Fail("windows", "must be an array of window objects");
    for (size_t i = 0; i < windows->size(); ++i) {
      JsonObject w((*windows)[i], "environment.windows[" + std::to_string(i) + "]", scene.source);
      WindowSpec win;
      win.direction = ReadDirection(w, "direction");
      win.width_deg = w.Number("width_deg", win.width_deg, 0.1, 170);
      win.height_deg = w.Number("height_deg", win.height_deg, 0.1, 170);
      win.radiance = w.Color("radiance", win.radiance, 1e6);
      w.Finish();
      e.windows.push_back(win);
    }
  }
  if (const json* f = OptionObject(o, "floor")) {
    JsonObject fl(*f, "environment.floor", scene.source);
    FloorSpec floor;
    floor.elevation_deg = fl.Number("elevation_deg", floor.elevation_deg, -90, 90);
    floor.color = fl.Color("color", floor.color, 1e3);
    fl.Finish();
    e.floor = floor;
  }
  o.Finish();
  const bool any_chrome = std::any_of(scene.spheres.begin(), scene.spheres.end(), [](auto& s) {
    return s.material == SphereMaterial::kChrome;
  });
  if (!any_chrome)
    throw InputError(scene.source,
                     "environment: only chrome spheres reflect it, and no sphere is chrome");
  return e;
}

FlareSpec ReadFlare(const json& j, const std::string& file) {
  JsonObject o(j, "flare", file);
  FlareSpec f;
  f.threshold = o.Number("threshold", f.threshold, 0.01, 1e6);
  f.bloom_radius_px = o.Number("bloom_radius_px", f.bloom_radius_px, 0.3, 100);
  f.bloom_strength = o.Number("bloom_strength", f.bloom_strength, 0, 1);
  f.star_points = o.Integer("star_points", f.star_points, 0, 64);
  f.star_length_px = o.Number("star_length_px", f.star_length_px, 1, 4096);
  f.star_strength = o.Number("star_strength", f.star_strength, 0, 1);
  f.star_angle_deg = o.Number("star_angle_deg", f.star_angle_deg, -360, 360);
  o.Finish();
  return f;
}

void ReadSpheres(JsonObject& top, Scene& scene) {
  const json* spheres = top.Child("spheres");
  if (!spheres) return;
  if (!spheres->is_array()) top.Fail("spheres", "must be an array of sphere objects");
  for (size_t i = 0; i < spheres->size(); ++i)
    scene.spheres.push_back(ReadSphere((*spheres)[i], "spheres[" + std::to_string(i) + "]", scene));
}

void ReadShadingEffects(JsonObject& top, Scene& scene) {
  const std::string& file = scene.source;
  if (const json* j = EffectObject(top, "shadows")) {
    JsonObject o(*j, "shadows", file);
    scene.shadows = ShadowSpec{o.Number("strength", 1, 0, 1)};
    o.Finish();
  }
  if (const json* j = EffectObject(top, "specular")) {
    JsonObject o(*j, "specular", file);
    SpecularSpec s;
    s.strength = o.Number("strength", s.strength, 0, 1e3);
    s.exponent = o.Number("exponent", s.exponent, 1, 1e7);
    o.Finish();
    scene.specular = s;
  }
  ReadSpheres(top, scene);
  if (const json* j = EffectObject(top, "environment"))
    scene.environment = ReadEnvironment(*j, scene);
  if (const json* j = EffectObject(top, "turntable")) scene.turntable = ReadTurntable(*j, scene);
  for (size_t i = 0; i < scene.spheres.size(); ++i)
    if (scene.spheres[i].on_table && !scene.turntable)
      throw InputError(scene.source, "spheres[" + std::to_string(i) +
                                         "].on_table: needs a turntable (there is none to ride)");
}

// The lamp: 1 px at least (the direction toward it is defined everywhere but at the lamp).
// The flash: sigma 0 gives power 1 in every image.
void ReadLampEffects(JsonObject& top, Scene& scene) {
  const std::string& file = scene.source;
  if (const json* j = EffectObject(top, "near_lamp")) {
    JsonObject o(*j, "near_lamp", file);
    scene.near_lamp = NearLampSpec{o.RequiredNumber("distance_px", 1, 1e9)};
    o.Finish();
  }
  if (const json* j = EffectObject(top, "flash")) {
    JsonObject o(*j, "flash", file);
    scene.flash = FlashSpec{o.Number("power_sigma", FlashSpec{}.power_sigma, 0, 10)};
    o.Finish();
  }
}

void ReadSensorEffects(JsonObject& top, Scene& scene) {
  const std::string& file = scene.source;
  if (const json* j = EffectObject(top, "vignetting")) {
    JsonObject o(*j, "vignetting", file);
    scene.vignetting = VignettingSpec{o.Number("strength", 0.3, 0, 1)};
    o.Finish();
  }
  if (const json* j = EffectObject(top, "exposure")) {
    JsonObject o(*j, "exposure", file);
    scene.exposure = ExposureSpec{o.Number("gain", 1, 0, 1e6)};
    o.Finish();
  }
  if (const json* j = EffectObject(top, "flare")) scene.flare = ReadFlare(*j, file);
  if (const json* j = EffectObject(top, "blur")) {
    JsonObject o(*j, "blur", file);
    scene.blur = BlurSpec{o.Number("sigma_px", BlurSpec{}.sigma_px, 0.1, 50)};
    o.Finish();
  }
  if (const json* j = EffectObject(top, "noise")) {
    JsonObject o(*j, "noise", file);
    SensorNoiseSpec n;
    n.sigma = o.Number("sigma", n.sigma, 0, 1);
    n.shot = o.Number("shot", n.shot, 0, 1);
    o.Finish();
    scene.noise = n;
  }
  if (const json* j = EffectObject(top, "response")) {
    JsonObject o(*j, "response", file);
    ResponseSpec r;
    r.knee = o.Number("knee", r.knee, 0, 0.99);
    r.desaturation = o.Number("desaturation", r.desaturation, 0, 1);
    r.gamma = o.Number("gamma", r.gamma, 0.1, 10);
    o.Finish();
    scene.response = r;
  }
}

OutputSpec ReadOutput(JsonObject& top, const std::string& file) {
  OutputSpec out;
  const json* j = top.Child("output");
  if (!j) return out;
  JsonObject o(*j, "output", file);
  std::string format = o.String("format", "png", {"png", "jpeg", "exr"});
  if (format == "png") {
    int depth = o.Integer("bit_depth", 8, 8, 16);
    if (depth != 8 && depth != 16) o.Fail("bit_depth", "must be 8 or 16");
    out.format = depth == 8 ? OutputFormat::kPng8 : OutputFormat::kPng16;
  } else if (format == "jpeg") {
    out.format = OutputFormat::kJpeg;
    out.jpeg_quality = o.Integer("quality", out.jpeg_quality, 1, 100);
  } else {
    out.format = OutputFormat::kExr;
  }
  const std::string encoding = o.String("encoding", "linear", {"linear", "srgb"});
  out.encoding = encoding == "srgb" ? OutputEncoding::kSrgb : OutputEncoding::kLinear;
  if (out.encoding == OutputEncoding::kSrgb && out.format == OutputFormat::kExr)
    o.Fail("encoding", "an EXR holds linear light: \"srgb\" is for 8- and 16-bit files");
  o.Finish();
  return out;
}
}  // namespace

void ReadEffects(JsonObject& top, Scene& scene) {
  ReadShadingEffects(top, scene);
  ReadLampEffects(top, scene);
  ReadSensorEffects(top, scene);
  scene.output = ReadOutput(top, scene.source);
}

int LightSpec::Count() const {
  switch (type) {
    case Type::kRings: {
      int n = 0;
      for (const Ring& r : rings) n += r.count;
      return n;
    }
    case Type::kList:
      return static_cast<int>(directions.size());
    default:
      return count;
  }
}

std::string OutputSpec::Extension() const {
  switch (format) {
    case OutputFormat::kJpeg:
      return ".jpg";
    case OutputFormat::kExr:
      return ".exr";
    default:
      return ".png";
  }
}

std::string Scene::Effects() const {
  std::string e = "lambert";
  if (shadows) e += ",shadows";
  if (specular) e += ",specular";
  if (turntable) e += ",turntable";
  if (!spheres.empty()) e += ",sphere";
  const auto any = [this](auto has) { return std::any_of(spheres.begin(), spheres.end(), has); };
  if (any([](const SphereSpec& s) { return s.material == SphereMaterial::kChrome; }))
    e += ",chrome";
  if (environment) e += ",environment";
  if (any([](const SphereSpec& s) { return s.backdrop.has_value(); })) e += ",backdrop";
  if (any([](const SphereSpec& s) { return s.stand.has_value(); })) e += ",stand";
  if (near_lamp) e += ",near_lamp";
  if (flash) e += ",flash";
  if (vignetting) e += ",vignetting";
  if (exposure) e += ",exposure";
  if (flare) e += ",flare";
  if (blur) e += ",blur";
  if (noise) e += ",noise";
  if (response) e += ",response";
  if (output.encoding == OutputEncoding::kSrgb) e += ",srgb";
  const char* formats[] = {",png8", ",png16", ",jpeg", ",exr"};
  return e + formats[static_cast<int>(output.format)];
}

}  // namespace ptm::sim
