// A learned kind's tables (model/learned.h) as JSON: the one place their fields are named for
// the compact form (model/compact_model.h, docs/formats.md "Compact learned model"). A new
// kind's fields go here, in both functions.
#pragma once

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "model/learned.h"

namespace ptm {

// {"kind", "planes", "kernel", "trend", "sigma", "ridge", "hull_limit_rad", "lights" [[x, y, z]],
//  "interp", "mean", "basis", "luminance_ptm"}: floats as JSON numbers (exact for floats).
nlohmann::json LearnedTablesToJson(const LearnedTables& tables);
// The tables of `j`, validated (LearnedTables::Validate) and prepared. Throws InputError naming
// `source` for a missing or mistyped field and for inconsistent tables.
std::shared_ptr<const LearnedTables> LearnedTablesFromJson(const nlohmann::json& j,
                                                           const std::string& source);

}  // namespace ptm
