#include "capture/sim/json.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <locale>
#include <sstream>

#include "capture/base/error.h"

namespace ptm::sim {
using nlohmann::json;

namespace {
std::string Show(double v) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(10);
  out << v;
  return out.str();
}

std::string Range(double lo, double hi) {
  const double big = std::numeric_limits<double>::max();
  if (hi >= big) return "at least " + Show(lo);
  if (lo <= -big) return "at most " + Show(hi);
  return "between " + Show(lo) + " and " + Show(hi);
}

// Edit distance, to suggest the key a typo meant.
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

double CheckedNumber(const json& v, double lo, double hi, const std::string& place,
                     const std::string& file) {
  if (!v.is_number()) throw InputError(file, place + ": must be a number");
  double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi)
    throw InputError(file, place + ": must be " + Range(lo, hi) + ", not " + Show(x));
  return x;
}
}  // namespace

JsonObject::JsonObject(const json& j, std::string where, std::string file)
    : j_(j), where_(std::move(where)), file_(std::move(file)) {
  if (!j_.is_object())
    throw InputError(
        file_, (where_.empty() ? std::string("the scene") : where_) + " must be a JSON object");
}

std::string JsonObject::Place(const std::string& key) const {
  return where_.empty() ? key : where_ + "." + key;
}

void JsonObject::Fail(const std::string& key, const std::string& problem) const {
  throw InputError(file_, Place(key) + ": " + problem);
}

bool JsonObject::Has(const char* key) const { return j_.contains(key); }

const json& JsonObject::Get(const char* key) {
  known_.insert(key);
  if (!j_.contains(key)) Fail(key, "missing");
  return j_.at(key);
}

const json* JsonObject::Child(const char* key) {
  known_.insert(key);
  return j_.contains(key) ? &j_.at(key) : nullptr;
}

double JsonObject::Number(const char* key, double fallback, double lo, double hi) {
  known_.insert(key);
  return Has(key) ? RequiredNumber(key, lo, hi) : fallback;
}

double JsonObject::RequiredNumber(const char* key, double lo, double hi) {
  return CheckedNumber(Get(key), lo, hi, Place(key), file_);
}

int JsonObject::Integer(const char* key, int fallback, int lo, int hi) {
  known_.insert(key);
  return Has(key) ? RequiredInteger(key, lo, hi) : fallback;
}

int JsonObject::RequiredInteger(const char* key, int lo, int hi) {
  const json& v = Get(key);
  if (!v.is_number_integer()) Fail(key, "must be a whole number");
  if (v.is_number_unsigned() && v.get<unsigned long long>() > static_cast<unsigned long long>(hi))
    Fail(key, "must be " + Range(lo, hi) + ", not " + v.dump());  // Would wrap as long long.
  long long x = v.get<long long>();
  if (x < lo || x > hi) Fail(key, "must be " + Range(lo, hi) + ", not " + std::to_string(x));
  return static_cast<int>(x);
}

uint64_t JsonObject::Seed(const char* key, uint64_t fallback) {
  known_.insert(key);
  if (!Has(key)) return fallback;
  const json& v = Get(key);
  if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long long>() < 0))
    Fail(key, "must be a non-negative whole number");
  return v.get<uint64_t>();
}

bool JsonObject::Bool(const char* key, bool fallback) {
  known_.insert(key);
  if (!Has(key)) return fallback;
  const json& v = Get(key);
  if (!v.is_boolean()) Fail(key, "must be true or false");
  return v.get<bool>();
}

std::string JsonObject::String(const char* key, const std::string& fallback,
                               std::initializer_list<const char*> allowed) {
  known_.insert(key);
  return Has(key) ? RequiredString(key, allowed) : fallback;
}

std::string JsonObject::RequiredString(const char* key,
                                       std::initializer_list<const char*> allowed) {
  const json& v = Get(key);
  if (!v.is_string()) Fail(key, "must be a string");
  std::string s = v.get<std::string>();
  std::string list;
  for (const char* a : allowed) {
    if (s == a) return s;
    list += (list.empty() ? "" : ", ") + std::string("\"") + a + "\"";
  }
  Fail(key, "must be one of " + list + ", not \"" + s + "\"");
}

Eigen::Vector2d JsonObject::Point(const char* key, double lo, double hi) {
  return ReadVector2(Get(key), Place(key), file_, lo, hi);
}

Eigen::Vector2d JsonObject::Point(const char* key, const Eigen::Vector2d& fallback, double lo,
                                  double hi) {
  known_.insert(key);
  return Has(key) ? Point(key, lo, hi) : fallback;
}

Eigen::Vector3d JsonObject::Color(const char* key, const Eigen::Vector3d& fallback, double hi) {
  known_.insert(key);
  if (!Has(key)) return fallback;
  Eigen::Vector3d c = ReadVector3(Get(key), Place(key), file_);
  if ((c.array() < 0).any() || (c.array() > hi).any())
    Fail(key, "each channel must be between 0 and " + Show(hi));
  return c;
}

std::vector<double> JsonObject::Numbers(const char* key, double lo, double hi) {
  const json& v = Get(key);
  if (!v.is_array() || v.empty()) Fail(key, "must be a non-empty array of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(CheckedNumber(v[i], lo, hi, Place(key) + "[" + std::to_string(i) + "]", file_));
  return out;
}

void JsonObject::Finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (known_.count(it.key())) continue;
    std::string list, closest;
    size_t best = 3;  // Suggest only keys within two edits.
    for (const std::string& k : known_) {
      list += (list.empty() ? "" : ", ") + k;
      if (size_t d = EditDistance(it.key(), k); d < best) best = d, closest = k;
    }
    throw InputError(file_, "unknown key '" + it.key() + "'" +
                                (where_.empty() ? std::string() : " in " + where_) +
                                (closest.empty() ? "" : " (did you mean '" + closest + "'?)") +
                                "; known here: " + list);
  }
}

Eigen::Vector3d ReadVector3(const json& j, const std::string& place, const std::string& file) {
  if (!j.is_array() || j.size() != 3)
    throw InputError(file, place + ": must be an array of three numbers");
  const double big = std::numeric_limits<double>::max();
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = CheckedNumber(j[k], -big, big, place, file);
  return v;
}

Eigen::Vector2d ReadVector2(const json& j, const std::string& place, const std::string& file,
                            double lo, double hi) {
  if (!j.is_array() || j.size() != 2) throw InputError(file, place + ": must be an array [x, y]");
  return {CheckedNumber(j[0], lo, hi, place + "[0]", file),
          CheckedNumber(j[1], lo, hi, place + "[1]", file)};
}

}  // namespace ptm::sim
