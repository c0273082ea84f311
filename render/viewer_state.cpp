#include "render/viewer_state.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>

namespace ptm {

ViewerState::ViewerState(int model_width, int model_height, const RenderOptions& render)
    : model_(model_width, model_height),
      window_(model_width, model_height),
      centre_(model_ * 0.5),
      render_(render) {
  render_.light_in_object.normalize();
}

void ViewerState::SetWindowSize(int width, int height) {
  window_ = glm::dvec2(std::max(width, 1), std::max(height, 1));
}

void ViewerState::FitToWindow() {
  zoom_ = std::clamp(std::min(window_.x / model_.x, window_.y / model_.y), kMinZoom, kMaxZoom);
  centre_ = model_ * 0.5;
}

glm::dvec2 ViewerState::WindowToModel(const glm::dvec2& p) const {
  return centre_ + (p - window_ * 0.5) / zoom_;
}

void ViewerState::ZoomAbout(const glm::dvec2& window_point, double factor) {
  const glm::dvec2 anchor = WindowToModel(window_point);
  zoom_ = std::clamp(zoom_ * factor, kMinZoom, kMaxZoom);
  // Solve WindowToModel(window_point) == anchor for the new centre.
  centre_ = anchor - (window_point - window_ * 0.5) / zoom_;
}

void ViewerState::Pan(const glm::dvec2& window_delta) { centre_ -= window_delta / zoom_; }

void ViewerState::SetLightFromCursor(const glm::dvec2& window_point) {
  const double radius = 0.5 * std::min(window_.x, window_.y);
  glm::dvec2 uv = (window_point - window_ * 0.5) / radius;
  uv.y = -uv.y;  // Window y runs down, the light's y up.
  const double r = glm::length(uv);
  if (r > 1) uv /= r;
  render_.light_in_object =
      Eigen::Vector3d(uv.x, uv.y, std::sqrt(std::max(0.0, 1 - glm::dot(uv, uv))));
}

void ViewerState::NudgeLight(double du, double dv) {
  glm::dvec2 uv(render_.light_in_object.x() + du, render_.light_in_object.y() + dv);
  const double r = glm::length(uv);
  if (r > 1) uv /= r;
  render_.light_in_object =
      Eigen::Vector3d(uv.x, uv.y, std::sqrt(std::max(0.0, 1 - glm::dot(uv, uv))));
}

void ViewerState::SetMode(RenderMode mode) { render_.mode = mode; }

void ViewerState::CycleMode() {
  switch (render_.mode) {
    case RenderMode::kDefault:
      render_.mode = RenderMode::kDiffuseGain;
      break;
    case RenderMode::kDiffuseGain:
      render_.mode = RenderMode::kSpecular;
      break;
    case RenderMode::kSpecular:
      render_.mode = RenderMode::kNormals;
      break;
    case RenderMode::kNormals:
      render_.mode = RenderMode::kDefault;
      break;
  }
}

void ViewerState::ScaleGain(double factor) {
  render_.diffuse_gain = std::clamp(render_.diffuse_gain * factor, kMinGain, kMaxGain);
}

void ViewerState::ScaleExponent(double factor) {
  render_.specular_exponent =
      std::clamp(render_.specular_exponent * factor, kMinExponent, kMaxExponent);
}

GlPlacement ViewerState::Placement() const {
  // Window position of model pixel p: (p - centre) * zoom + window / 2; clip x = 2 x / w - 1,
  // clip y = 1 - 2 y / h (window y runs down, clip y up).
  GlPlacement p;
  p.scale_x = static_cast<float>(2 * zoom_ / window_.x);
  p.scale_y = static_cast<float>(-2 * zoom_ / window_.y);
  p.offset_x = static_cast<float>(-2 * centre_.x * zoom_ / window_.x);
  p.offset_y = static_cast<float>(2 * centre_.y * zoom_ / window_.y);
  return p;
}

std::string ViewerState::Title(const std::string& name) const {
  char mode[96];
  switch (render_.mode) {
    case RenderMode::kDiffuseGain:
      std::snprintf(mode, sizeof(mode), "diffuse-gain %.2f", render_.diffuse_gain);
      break;
    case RenderMode::kSpecular:
      std::snprintf(mode, sizeof(mode), "specular kd %.2f ks %.2f exponent %.0f",
                    render_.specular_kd, render_.specular_ks, render_.specular_exponent);
      break;
    default:
      std::snprintf(mode, sizeof(mode), "%s", RenderModeName(render_.mode).c_str());
  }
  const Eigen::Vector3d& l = render_.light_in_object;
  char text[256];
  std::snprintf(text, sizeof(text), " | %s | light (%.3f, %.3f, %.3f) | zoom %.0f%%", mode, l.x(),
                l.y(), l.z(), zoom_ * 100);
  return name + text;
}

}  // namespace ptm
