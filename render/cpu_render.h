// The CPU reference renderer: evaluates a model for one light, in every mode, on all cores.
// Formulas follow formats.md (RTIViewer's); the GL renderer must match them.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "model/model.h"

namespace ptm {

enum class RenderMode { kDefault, kNormals, kDiffuseGain, kSpecular };
std::string RenderModeName(RenderMode mode);
bool ParseRenderMode(const std::string& name, RenderMode* mode);

struct RenderOptions {
  Eigen::Vector3d light_in_object{0, 0, 1};  // Unit light, model's frame; normalised on use.
  RenderMode mode = RenderMode::kDefault;
  double diffuse_gain = 2.0;        // Diffuse-gain factor g (RTIViewer default 2).
  double specular_kd = 0.4;         // Specular enhancement: diffuse weight (RTIViewer 0.4).
  double specular_ks = 0.7;         // Specular enhancement: specular weight (RTIViewer 0.7).
  double specular_exponent = 75.0;  // Specular enhancement: Phong exponent (RTIViewer 75).
  int threads = 0;                  // 0: all hardware threads.
};

// Renders the model: CV_32FC3 (RGB order) or CV_32FC1 for grey models, normalised values
// (1.0 = the photos' full scale), top row first, not clamped. Normals mode gives (n+1)/2.
cv::Mat RenderModel(const Model& model, const RenderOptions& options);
// The same into `out`, reallocated only when its size or type differs: interactive and
// repeated rendering reuses one buffer (fresh pages cost more than the evaluation here).
void RenderModel(const Model& model, const RenderOptions& options, cv::Mat* out);

// Converts a render to what is written to disk: clamped, sRGB-encoded when the model is in
// linear light, BGR, 8-bit when value_max is 255 (8-bit photos), else 16-bit.
cv::Mat RenderToImage(const cv::Mat& render, const Model& model);

}  // namespace ptm
