#include "model/learned_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "capture/base/error.h"

namespace ptm {
namespace {
using nlohmann::json;

const json& Field(const json& j, const char* key, const std::string& src) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(src, std::string("learned model tables lack '") + key + "'");
  return *it;
}
double Number(const json& j, const char* key, const std::string& src) {
  const json& v = Field(j, key, src);
  if (!v.is_number())
    throw InputError(src, std::string("learned model tables: '") + key + "' is not a number");
  return v.get<double>();
}
std::string Text(const json& j, const char* key, const std::string& src) {
  const json& v = Field(j, key, src);
  if (!v.is_string())
    throw InputError(src, std::string("learned model tables: '") + key + "' is not a string");
  return v.get<std::string>();
}
// Bounded before it is copied: no table is longer than kMaxFloats.
std::vector<float> Floats(const json& j, const char* key, const std::string& src) {
  constexpr size_t kMaxFloats = 3 * 4100 * (kMaxLearnedPlanes + 1);
  const json& v = Field(j, key, src);
  if (!v.is_array() || v.size() > kMaxFloats)
    throw InputError(src,
                     std::string("learned model tables: '") + key + "' is not an array of numbers");
  std::vector<float> out;
  out.reserve(v.size());
  for (const json& x : v) {
    if (!x.is_number())
      throw InputError(src, std::string("learned model tables: '") + key + "' holds a non-number");
    const double d = x.get<double>();
    if (!(std::abs(d) < 3e38))
      throw InputError(
          src, std::string("learned model tables: '") + key + "' holds a value out of range");
    out.push_back(static_cast<float>(d));
  }
  return out;
}
}  // namespace

json LearnedTablesToJson(const LearnedTables& t) {
  json lights = json::array();
  for (const Eigen::Vector3d& l : t.lights)
    lights.push_back(
        {static_cast<float>(l.x()), static_cast<float>(l.y()), static_cast<float>(l.z())});
  json j = {{"kind", t.kind},
            {"planes", t.planes},
            {"kernel", LearnedKernel(t.kind)},
            {"trend", LearnedTrend(t.kind)},
            {"ridge", t.ridge},
            {"hull_limit_rad", t.hull_limit_rad},
            {"lights", lights},
            {"interp", t.interp},
            {"mean", t.mean},
            {"basis", t.basis},
            {"luminance_ptm", t.luminance_ptm}};
  // rbf's Gaussian width, or bilinear's grid (as the native file's attributes).
  if (t.kind == "bilinear")
    j["grid"] = t.grid;
  else
    j["sigma"] = t.sigma;
  return j;
}

std::shared_ptr<const LearnedTables> LearnedTablesFromJson(const json& j, const std::string& src) {
  if (!j.is_object()) throw InputError(src, "learned model tables are not a JSON object");
  auto t = std::make_shared<LearnedTables>();
  t->kind = Text(j, "kind", src);
  const double planes = Number(j, "planes", src);
  if (!(planes >= 1 && planes <= kMaxLearnedPlanes) || planes != std::floor(planes))
    throw InputError(src, "learned model tables: plane count out of range");
  t->planes = static_cast<int>(planes);
  if (Text(j, "kernel", src) != LearnedKernel(t->kind) ||
      Text(j, "trend", src) != LearnedTrend(t->kind))
    throw InputError(src, "learned model tables: unknown kernel or trend for the kind " + t->kind);
  if (t->kind == "bilinear") {
    const double grid = Number(j, "grid", src);
    if (!(grid >= 0 && grid <= 1e6) || grid != std::floor(grid))  // Validate bounds it.
      throw InputError(src, "learned model tables: grid is not a whole number");
    t->grid = static_cast<int>(grid);
    t->sigma = 0;
  } else {
    t->sigma = Number(j, "sigma", src);
  }
  t->ridge = Number(j, "ridge", src);
  t->hull_limit_rad = Number(j, "hull_limit_rad", src);
  const json& lights = Field(j, "lights", src);
  if (!lights.is_array() || lights.size() > 4096)
    throw InputError(src, "learned model tables: 'lights' is not an array of at most 4096 lights");
  for (const json& l : lights) {
    if (!l.is_array() || l.size() != 3 || !l[0].is_number() || !l[1].is_number() ||
        !l[2].is_number())
      throw InputError(src, "learned model tables: a light is not [x, y, z]");
    const Eigen::Vector3d v(l[0].get<double>(), l[1].get<double>(), l[2].get<double>());
    // Stored as floats: unit to float rounding, renormalised as the native reader does.
    t->lights.push_back(v.allFinite() && std::abs(v.norm() - 1) < 1e-3 ? v.normalized() : v);
  }
  t->interp = Floats(j, "interp", src);
  t->mean = Floats(j, "mean", src);
  t->basis = Floats(j, "basis", src);
  t->luminance_ptm = Floats(j, "luminance_ptm", src);
  t->Validate(src);
  t->Prepare();
  return t;
}

}  // namespace ptm
