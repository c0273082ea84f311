// The simulator: renders a synthetic capture, with ground truth, from a JSON scene.
// Each physical effect is its own optional pass that runs only when the scene names it
// (docs/simulator.md lists the scene keys). Output folder layout:
//   images/img_NNN.png (or .jpg / 16-bit .png / .exr)   the photographs
//   capture.json                                       the manifest (lights in camera frame;
//                                                      also in object frame when not turned)
//   truth/lights_camera.lp, truth/lights_object.lp      per-image light directions
//   truth/normals.exr, truth/normals.png, truth/albedo.png, truth/mask.png
//   truth/turntable.json                                angles and centre (turntable scenes),
//                                                      per-image centres of spheres on the table
//   truth/heldout.lp, truth/heldout/held_NNN.png        renders at held-out lights (object
//                                                      frame, unturned, noise-free)
#pragma once

#include <filesystem>
#include <string>

namespace ptm {

struct SimulateOptions {
  bool quiet = false;  // No progress on stderr.
};

struct SimulateSummary {
  int images = 0;            // Photographs written.
  int heldout = 0;           // Held-out truth renders written.
  int width = 0, height = 0;
  std::string effects;       // The passes that ran, comma-separated.
  double seconds = 0;
  std::filesystem::path capture_path;  // DIR/capture.json
};

// Throws InputError naming the scene file for bad JSON, unknown keys or out-of-range values.
SimulateSummary Simulate(const std::filesystem::path& scene_path, const std::filesystem::path& out_dir,
                         const SimulateOptions& options);

}  // namespace ptm
