// The sphere's outline as the edge of a blurred disc, fitted over all the images at once.
//
// Near the rim, image k along angular bin j (a few pixels of arc) is modelled, per pixel at
// signed distance d from the outline (OutlineResidual: the circle, or the perspective cone;
// positive outside), as
//
//   I_k(d) = in_kj + step_kj E + slope_kj d E + limb_kj C(d, s, r)
//
// E the step blurred by the lens' spread sigma and integrated over the pixel's square (seen
// along the rim's normal: rim::PixelStep; s^2 = sigma^2 + 1/12 the two spreads together),
// moved inward by the disc's curvature (s^2 / 2r), the outside's slope (a textured or shaded
// background),
// C the blurred limb sqrt(2 max(0, -d) / r): how the normal's z, and with it any shading or
// reflection that varies smoothly over the ball, rises from the rim inward (a white ball's
// Lambertian limb, a black glossy ball's faint shading). The four levels are linear: for a given
// circle and spread they are solved in closed form per image and bin (variable projection), so
// the fit itself has only {cx, cy, r, sigma}, Gauss-Newton on the projected residuals.
//
// Every image adds what its rim shows: a bright-on-dark rim in one image, the shadowed side of a
// white ball dark against a lit background in another, a chrome ball's reflections that change
// from image to image, none where the ball and the background match. A cell (image, bin) that
// the model fits far worse than the image's others (a highlight crossing the rim, flare) is
// down-weighted. Then each bin's own radial offset, with the rest held, is its edge point; bins
// whose step is not significant over the images carry none, and the circle most bins agree on
// (least median, Tukey) decides which bins the last fit uses: a stand, a table edge or a
// reflected edge inside a chrome ball, the same in every image, moves a minority of bins.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "lights/sphere_model.h"

namespace ptm::lights {

struct RimModelOptions {
  double reach_px = 4;     // The rim is looked for within this distance of the start.
  double blur_px = 0;      // The lens' spread (Gaussian sigma, px) when stated; 0: measured.
  double bin_px = 6;       // Arc length of one angular bin (at least 32 bins, at most 720).
  double min_snr = 6;      // A bin shows the rim when its steps over the images exceed this many
                           // noise deviations (root of the sum of squares over the images).
  double noise_floor = 0;  // Least pixel noise (linear, full scale 1): the quantisation.
  int max_images = 128;    // Evenly spaced images used.
};

struct RimModelFit {
  Eigen::Vector3d geom{0, 0, 0};  // {cx, cy, r}, pixels.
  // Its covariance from the pixels' noise (the inverse of the projected information, the
  // spread marginalised); an error shared by an arc of the rim is not in it.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double blur_px = 0;                  // The lens' spread (measured, or as stated).
  std::vector<Eigen::Vector2d> edges;  // Each kept bin's edge point (outline model, pixels).
  int bins_inside = 0;                 // Bins whose band lies in the image.
  int bins_with_rim = 0;               // Of them, those whose step is significant.
  double rms_px = 0;                   // RMS of the kept edges about the outline.
  double contrast = 0;                 // Median over kept bins of the largest |step| (linear).
  int images = 0;                      // Images used.
  int iterations = 0;                  // Gauss-Newton steps over all stages.
  bool converged = false;              // The final stage converged inside the reach.
};

// `images` are equally sized CV_32F crops (linear light, full scale 1, NaN where a pixel is not
// valid) whose top-left is at `offset` in image pixels; `start` = {cx, cy, r} in image pixels.
// Never throws for weak evidence: the counts say how much rim was found (a caller decides).
RimModelFit FitRimModel(const std::vector<const cv::Mat*>& images, cv::Point offset,
                        const CameraModel& camera, const Eigen::Vector3d& start,
                        const RimModelOptions& options);

}  // namespace ptm::lights
