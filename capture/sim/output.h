// Writing the simulator's ground truth (truth/ of the output folder).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/sim/scene.h"
#include "capture/sim/surface.h"

namespace ptm::sim {

// The truth maps at the reference pose, where object and camera frames coincide. The spheres
// are painted into the normals and albedo (where they cover at least half a pixel) and are 0 in
// the mask (wherever any of them shows).
struct TruthMaps {
  cv::Mat normal;  // CV_32FC3 (x, y UP, z), camera frame.
  cv::Mat albedo;  // CV_32FC3 linear RGB.
  cv::Mat mask;    // CV_8U: 255 on the object's surface, 0 on spheres and the static surround.
};
TruthMaps MakeTruthMaps(const Scene& scene, const ObjectMaps& maps);

// One writer per file, so they can run beside the renders: truth/normals.exr (float, R = x,
// G = y, B = z), truth/normals.png (8-bit, (n + 1) / 2), truth/albedo.png (16-bit linear RGB),
// truth/mask.png (8-bit). The writers hold references to `truth`, which must outlive them.
std::vector<std::function<void()>> TruthMapWriters(const TruthMaps& truth,
                                                   const std::filesystem::path& truth_dir);

// truth/turntable.json: centre, surround radius (or "frame": "whole") and one angle per image
// (turntable scenes); with spheres "on_table", each image also lists where they are in it.
void WriteTurntableTruth(const Scene& scene, const std::vector<std::string>& image_names,
                         const std::filesystem::path& path);

// One capture image's lamp, as rendered.
struct LampTruth {
  std::string name;                        // The image's file name.
  Eigen::Vector3d light_in_camera;         // The light set's direction (as in the manifest).
  std::optional<Eigen::Vector3d> lamp_px;  // Near lamp: its position (lamp.h); none: distant.
  double power = 1;                        // Flash power.
};

// truth/lamps.json (scenes with "near_lamp" or "flash"): per capture image its light direction,
// the lamp's position (near lamp: relative to the object-plane centre, camera frame, y UP, pixels)
// and its flash power. The held-out images are not listed: distant lights at power 1.
void WriteLampTruth(const Scene& scene, const std::vector<LampTruth>& lamps,
                    const std::filesystem::path& path);

}  // namespace ptm::sim
