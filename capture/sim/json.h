// Strict reading of one JSON object of the scene: every key is looked up through a typed, range-
// checked accessor that marks it known, and Finish() rejects whatever is left, naming the key,
// where it sits and the file. Messages read "scene.json: surface.features[2].sigma_px: ...".
#pragma once

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace ptm::sim {

class JsonObject {
 public:
  // Throws InputError when `j` is not an object. `where` is the dotted place ("" at top level).
  JsonObject(const nlohmann::json& j, std::string where, std::string file);

  bool Has(const char* key) const;
  double Number(const char* key, double fallback, double lo, double hi);
  double RequiredNumber(const char* key, double lo, double hi);
  int Integer(const char* key, int fallback, int lo, int hi);
  int RequiredInteger(const char* key, int lo, int hi);
  uint64_t Seed(const char* key, uint64_t fallback);
  bool Bool(const char* key, bool fallback);
  std::string String(const char* key, const std::string& fallback,
                     std::initializer_list<const char*> allowed);
  std::string RequiredString(const char* key, std::initializer_list<const char*> allowed);
  // [x, y] with both coordinates in [lo, hi].
  Eigen::Vector2d Point(const char* key, double lo, double hi);
  Eigen::Vector2d Point(const char* key, const Eigen::Vector2d& fallback, double lo, double hi);
  // [r, g, b], each in [0, hi].
  Eigen::Vector3d Color(const char* key, const Eigen::Vector3d& fallback, double hi = 1);
  std::vector<double> Numbers(const char* key, double lo, double hi);  // Required non-empty.
  // The child value (marked known) and its place; nullptr when absent.
  const nlohmann::json* Child(const char* key);
  std::string Place(const std::string& key) const;  // "where.key", or "key" at top level.
  const std::string& where() const { return where_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void Fail(const std::string& key, const std::string& problem) const;
  void Finish() const;  // Throws for the first key that no accessor asked for.

 private:
  const nlohmann::json& Get(const char* key);  // Marks known; throws when missing.
  const nlohmann::json& j_;
  std::string where_, file_;
  std::set<std::string> known_;
};

// Reads a colour or vector value that is not inside a JsonObject (an array element).
Eigen::Vector3d ReadVector3(const nlohmann::json& j, const std::string& place,
                            const std::string& file);
Eigen::Vector2d ReadVector2(const nlohmann::json& j, const std::string& place,
                            const std::string& file, double lo, double hi);

}  // namespace ptm::sim
