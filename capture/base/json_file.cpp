#include "capture/base/json_file.h"

#include <cstdint>
#include <fstream>

#include "capture/base/error.h"

namespace ptm {

nlohmann::json ReadVersionedJson(const std::filesystem::path& path, const std::string& format_name, int newest,
                                 const std::string& what) {
  using nlohmann::json;
  const std::string src = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(src, "cannot open " + what);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(src, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("format") || !j["format"].is_string() || j["format"] != format_name)
    throw InputError(src, "not a " + what + " (\"format\" must be \"" + format_name + "\")");
  if (!j.contains("format_version") || !j["format_version"].is_number_integer())
    throw InputError(src, "missing integer \"format_version\"");
  const json& v = j["format_version"];
  const bool known = v.is_number_unsigned() ? v.get<uint64_t>() >= 1 && v.get<uint64_t>() <= static_cast<uint64_t>(newest)
                                            : v.get<int64_t>() >= 1 && v.get<int64_t>() <= newest;
  if (!known)
    throw InputError(src, "format_version " + v.dump() + " is not supported (this ptm reads 1.." +
                              std::to_string(newest) + ")");
  return j;
}

}  // namespace ptm
