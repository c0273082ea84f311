// The interactive viewer (GLFW window, GL 3.3 core, the GL renderer): drag to move the light,
// wheel and right- or shift-drag to zoom and pan, keys for modes, gain and exponent. Needs an
// X display (run tests under xvfb-run); the offscreen path is GlOffscreenRenderer.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "model/model.h"
#include "render/cpu_render.h"
#include "render/viewer_state.h"

namespace ptm {

struct ViewerOptions {
  RenderOptions render;            // Initial light, mode, gain, specular weights and exponent.
  std::string title = "ptm view";  // Leads the window title (the model's file name).
  int max_window_width = 1280;     // The window opens at the model's size, shrunk to fit these;
  int max_window_height = 960;     // the model is then zoomed out to be shown whole.
  bool overlay = true;             // Draw the light-direction widget in the bottom-left corner.
  bool verbose = true;             // Print the keys and the GL renderer on stderr.
};

// The keys and mouse bindings, one per line (for --help and the start-up message).
std::string ViewerControls();

// Opens the window and runs until it is closed (Esc, Q or the window's close button). Throws
// GlError when no window or GL 3.3 core context can be created (no DISPLAY, for instance).
void RunViewer(const Model& model, const ViewerOptions& options);

// One frame at the model's size through the viewer's GL path (a hidden GLFW window's context,
// an offscreen float framebuffer), in RenderModel's layout: the viewer's screenshot.
cv::Mat ViewerScreenshot(const Model& model, const RenderOptions& render);

// What the window shows for `state` (the model placed by its zoom and pan on the background,
// the overlay when asked), drawn into a hidden window of state.window_size() and read back
// from its framebuffer: CV_8UC3, RGB, top row first. For tests of the placement. With
// `after_offscreen_pass`, an offscreen render comes first: the condition under which Mesa
// flips gl_FragCoord.y in the window (docs/rendering.md), which the drawing must not feel.
cv::Mat ViewerWindowFrame(const Model& model, const ViewerState& state, bool overlay,
                          bool after_offscreen_pass = false);

// The viewer's interactivity: `frames` frames of `state` (its window size, zoom and pan) drawn
// into a hidden window as the viewer draws them, the light dragged on a circle, each finished
// (glFinish) before the next; the seconds of each, after one unmeasured frame (the upload's
// first touch). For bench/viewer_bench.
std::vector<double> ViewerFrameSeconds(const Model& model, const ViewerState& state, int frames);

}  // namespace ptm
