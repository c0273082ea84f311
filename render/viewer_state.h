// The viewer's state and the maths of its interaction (zoom, pan, light from the cursor),
// free of GL and GLFW so tests drive it without a window. Window coordinates are GLFW's
// cursor coordinates: pixels, origin at the top-left corner, y down.
#pragma once

#include <glm/vec2.hpp>
#include <string>

#include "render/cpu_render.h"
#include "render/gl_renderer.h"

namespace ptm {

class ViewerState {
 public:
  ViewerState(int model_width, int model_height, const RenderOptions& render);

  // A resize keeps the model point at the window centre and the zoom.
  void SetWindowSize(int width, int height);
  // The whole model, centred, as large as the window allows (smaller than 1:1 when needed).
  void FitToWindow();
  // Multiplies the zoom by `factor` (clamped to kMinZoom..kMaxZoom) keeping the model point
  // under `window_point` where it is.
  void ZoomAbout(const glm::dvec2& window_point, double factor);
  // Moves the model with the cursor by `window_delta` pixels.
  void Pan(const glm::dvec2& window_delta);
  // The light under the cursor on the disc inscribed in the window: the centre is (0, 0, 1),
  // the disc's edge the horizon (z = 0); outside the disc the light stays on the horizon.
  void SetLightFromCursor(const glm::dvec2& window_point);
  // Moves the light's (lu, lv) by (du, dv), kept in the unit disc.
  void NudgeLight(double du, double dv);

  void SetMode(RenderMode mode);
  void CycleMode();                   // default -> diffuse-gain -> specular -> normals -> ...
  void ScaleGain(double factor);      // Diffuse gain, kept in kMinGain..kMaxGain.
  void ScaleExponent(double factor);  // Specular exponent, kept in kMinExponent..kMaxExponent.

  glm::dvec2 WindowToModel(const glm::dvec2& window_point) const;  // Model (col, row) pixels.
  GlPlacement Placement() const;  // For GlRenderer::Draw in a viewport of the whole window.
  // "name | specular kd 0.40 ks 0.70 exponent 75 | light (0.300, 0.500, 0.812) | zoom 50%".
  std::string Title(const std::string& name) const;

  const RenderOptions& render() const { return render_; }
  double zoom() const { return zoom_; }
  const glm::dvec2& window_size() const { return window_; }

  static constexpr double kMinZoom = 1.0 / 64;  // Window pixels per model pixel.
  static constexpr double kMaxZoom = 64;
  static constexpr double kMinGain = 0.1, kMaxGain = 20;
  static constexpr double kMinExponent = 1, kMaxExponent = 1000;

 private:
  glm::dvec2 model_;
  glm::dvec2 window_;
  glm::dvec2 centre_;  // Model point (pixels) at the window's centre.
  double zoom_ = 1;
  RenderOptions render_;
};

}  // namespace ptm
