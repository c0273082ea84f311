// Small pieces every subcommand shares: --quiet, light parsing, argument normalisation.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <opencv2/core/types.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "model/model.h"

namespace ptm::cli {

// Rewrites "--opt -0.3,0.5,0.8" as "--opt=-0.3,0.5,0.8" so a value that starts with a minus
// sign is not taken for an option (people type lights that way).
std::vector<std::string> NormaliseArgs(int argc, char** argv);

// Adds -q,--quiet to a subcommand; QuietRequested() tells whether any was given.
void AddQuietFlag(CLI::App* command);
bool QuietRequested();

// A light as people type it: "x,y,z" (normalised), "x,y" (z = sqrt(1 - x^2 - y^2), the PTM
// lu,lv convention), or "az=A,el=E" in degrees (azimuth from +x toward +y, elevation above
// the surface). Throws UsageError with the accepted forms.
Eigen::Vector3d ParseLight(const std::string& text);

// A rectangle as people type it: "x,y,width,height" in pixels. Throws UsageError naming `option`.
cv::Rect ParseRegion(const std::string& text, const std::string& option);

// Reads a model for `command` after checking, from its header alone, that the machine's memory
// (capture/base/memory.h: MemAvailable, or PTM_MEMORY_LIMIT_MIB) holds the larger of the
// reader's peak (ModelReadBytes) and the model's floats plus `extra_bytes_per_pixel` per pixel
// (the command's own images). Throws ResourceError (exit 4) naming the file and the numbers.
Model ReadModelWithinMemory(const std::string& path, const std::string& command, uint64_t extra_bytes_per_pixel);

// "1.23 s", classic locale.
std::string FormatSeconds(double seconds);

}  // namespace ptm::cli
