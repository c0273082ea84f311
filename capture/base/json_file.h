// Reading the project's versioned JSON files (capture.json, lights.json, registration.json):
// every one starts with "format" (its name) and "format_version" (an integer, 1 up to the
// newest this build writes).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace ptm {

// Parses `path` and checks its "format" is the string `format_name` and its "format_version"
// an integer in 1..newest, compared unconverted (2^32 + 1 is not 1). Throws InputError naming
// the file: cannot open, not valid JSON, "not a <what> (...)", a missing or unknown version.
nlohmann::json ReadVersionedJson(const std::filesystem::path& path, const std::string& format_name, int newest,
                                 const std::string& what);

}  // namespace ptm
