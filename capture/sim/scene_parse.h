// Pieces of the scene reader shared between its source files (internal).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "capture/sim/json.h"
#include "capture/sim/scene.h"

namespace ptm::sim {

// A light set: {"type": "spiral" | "rings" | "arc" | "list", ...}; `place` names it in messages.
LightSpec ReadLightSpec(const nlohmann::json& j, const std::string& place, const std::string& file);

// The optional effects and the output format, from the top-level object (after the light sets,
// which the turntable's angle list is checked against).
void ReadEffects(JsonObject& top, Scene& scene);

}  // namespace ptm::sim
