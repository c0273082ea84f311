// The joint refinement of one sphere with Ceres.
//
// The sphere's circle geom = {cx, cy, r} is the rim's (rim_model.h), held; its covariance is
// given (the rim model's, its arcs' jackknife included, or a standing hint's). Parameters per
// image: its light direction (a unit vector on ceres::SphereManifold<3>) and lobe {height A,
// background b, log sharpness k, and on a white ball its diffuse shading's d}. Residuals, each
// through the robust loss and divided by the robust standard deviation (re-estimated after a
// first solve), for every pixel of every highlight window: b + the mean over s x s sub-samples
// of A exp(k (n . h - 1)) (+ max(0, n . d)) minus the observed grey value, h = normalize(l + v),
// n and v the normal and view vector at the sub-sample. A saturated pixel only says "at least
// the saturation level": its residual is zero once the model reaches it.
// The lobe is symmetric about h in the sphere's normal space, so foreshortening near the rim,
// pixel integration and clipped cores, which bias an image-space centroid, are modelled rather
// than averaged. Each image's information matrix gives its light's covariance (refine.cpp,
// Covariances).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "lights/sphere_model.h"

namespace ptm::lights {

struct RefineOptions {
  std::string loss = "huber";  // huber | cauchy | none
  double loss_scale = 2;       // In standard deviations.
  int supersample = 3;         // Sub-samples per pixel side in the lobe model.
  int max_iterations = 50;     // Per solve.
  int threads = 1;
};

struct RefineImage {
  const cv::Mat* grey = nullptr;    // CV_32F crop, linear, full scale 1 (NaN: not valid).
  const cv::Mat* median = nullptr;  // The median crop: where it is saturated nothing shows.
  cv::Point offset{0, 0};           // Its top-left in image pixels.
  Eigen::Vector2d centroid_px{0, 0};
  double blob_radius_px = 2;       // Radius of the highlight's quarter-peak area.
  Eigen::Vector3d light{0, 0, 1};  // Closed-form start.
  double peak = 1, background = 0;
  bool saturated = false;            // Some of the highlight is saturated ...
  int saturated_px = 0;              // ... this many of its pixels.
  Eigen::Vector3d diffuse{0, 0, 0};  // The shading's start (diffuse_background).
};

struct RefineProblem {
  CameraModel camera;
  Eigen::Vector3d geom{0, 0, 0};  // The circle (the rim model's, or a hint's), held.
  // Its covariance from its own fit (the rim model's), or a standing hint's tolerance.
  Eigen::Matrix3d geom_covariance = Eigen::Matrix3d::Zero();
  double pixel_sigma = 0.01;        // Starting deviation (re-estimated).
  double pixel_sigma_floor = 1e-4;  // Quantisation: the deviation never drops below this.
  double saturation = HUGE_VAL;     // Grey level counted as saturated.
  double rim_margin_px = 1.5;       // Window pixels this close to the outline are left out.
  double blur_px = 0;               // The lens' spread (the rim's): the lobe is blurred by it.
  // The lobe sits on a white ball's diffuse shading, ambient + max(0, n . d), else on a
  // constant (a dark glossy or chrome ball, where a shading term only trades with the lobe).
  bool diffuse_background = false;
  std::vector<RefineImage> images;
};

struct RefineResult {
  Eigen::Vector3d geom{0, 0, 0};
  Eigen::Matrix3d geom_covariance = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector3d> lights;  // Unit, per RefineProblem::images.
  // One standard deviation along the worst axis, of the highlight's pixels and the rim's circle
  // together (the root of the sum of each's worst-axis variance); NaN where the pixels do not
  // determine the light.
  std::vector<double> uncertainty_deg;
  std::vector<Eigen::Vector3d> lobes;  // {A, b, k} (k itself, not its log).
  std::vector<bool> refined;           // Image k had window pixels (else its light is the start).
  double pixel_sigma = 0;              // As re-estimated.
  int iterations = 0, residuals = 0;
  double initial_cost = 0, final_cost = 0;
  bool usable = false;
  bool covariance_ok = false;  // Every refined light's uncertainty is known.
  std::string report;          // Ceres' BriefReport of the final solve.
  double seconds_solve = 0, seconds_covariance = 0;
};

// The variance (rad^2, worst axis) the sphere's own uncertainty adds to a light: the light
// reflected at the same highlight pixel moves with the circle.
double GeometryVariance(const CameraModel& camera, const Eigen::Vector3d& geom,
                        const Eigen::Matrix3d& geom_covariance, const Eigen::Vector3d& light);

// Throws NumericalError when Ceres reports an unusable solution.
RefineResult RefineSphere(const RefineProblem& problem, const RefineOptions& options);

}  // namespace ptm::lights
