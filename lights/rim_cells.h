// Internal to the rim model (rim_model.h): the pixels near the rim, the model's basis, and the
// closed-form solve of every cell's levels (a cell: one image along one angular bin).
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "lights/sphere_model.h"

namespace ptm::lights::rim {

inline constexpr double kPixelVariance = 1.0 / 12;  // A pixel's box, as a variance (px^2).
using Levels = Eigen::Vector4d;                     // A cell's levels, on the model's basis.
using LevelsMatrix = Eigen::Matrix4d;
inline constexpr int kMinCellPixels = 8;  // Fewer valid pixels: the cell is unsolved.

struct Geometry {
  Eigen::Vector4d p{0, 0, 0, 0};  // cx, cy, r, sigma (the lens' spread).
  // The model's spread: the lens' and the pixel's box together.
  double Spread() const { return std::sqrt(p[3] * p[3] + kPixelVariance); }
};

// The pixels about the start, read once: positions and, per image, values.
struct Pixels {
  std::vector<Eigen::Vector2d> xy;
  std::vector<std::vector<float>> values;  // [image][pixel], NaN where not valid.
  std::vector<bool> has_invalid;           // [image]: some of its values are NaN.
  cv::Size crop;
  cv::Point offset;
  double radius = 0;  // Gathered within this distance of the start's outline.
};

// The pixels of `images` (CV_32F, top-left at `offset`) within `radius_px` of the outline
// `start`.
Pixels Gather(const std::vector<const cv::Mat*>& images, cv::Point offset,
              const CameraModel& camera, const Eigen::Vector3d& start, double radius_px);

// Which pixels and bins a fit uses (fixed while it differentiates).
struct Layout {
  std::vector<int> pixel, bin;  // Indices into Pixels::xy; their bins.
  int bins = 0;
  double band = 3;  // Half-width of the band about the outline.
};

int BinCount(double r, double bin_px);
// The angle of the middle of bin b (image frame, rows down), radians.
double BinAngle(int b, int bins);
Layout MakeLayout(const Pixels& g, const CameraModel& camera, const Geometry& geo, double band,
                  int bins, const std::vector<bool>& use_bin);

// The basis {1, E, (d / h) E, limb} at signed distance d for spread s and band h: a level, the
// step, the outside's slope and the limb inside. (A slope inside too trades with the limb and
// the step: it moved a JPEG chrome ball's circle by 0.8 px.)
// r: the outline's radius (px), whose curvature moves the blurred step inward by s^2 / 2r;
// (nx, ny): the outline's outward normal there, which sets the pixel's footprint (PixelStep).
Levels Basis(double d, double s, double h, double r, double nx, double ny);

// The unit step at signed distance x (positive outside) blurred by a Gaussian lens of `sigma`
// and integrated over the pixel: its unit square seen along the normal (nx, ny) is two boxes
// of widths |nx| and |ny| (a trapezoid, of variance 1/12 whatever the normal).
double PixelStep(double x, double sigma, double nx, double ny);

// Per image, the pixels' noise deviation; per cell its weight.
struct Weights {
  std::vector<double> sigma;              // [image]
  std::vector<std::vector<double>> cell;  // [image][bin]
};
Weights UnitWeights(size_t images, int bins, double sigma);

struct CellFit {
  std::vector<std::vector<Levels>> levels;    // [image][bin]
  std::vector<std::vector<double>> residual;  // [image][layout pixel], model - value
  std::vector<std::vector<int>> count;        // [image][bin]: valid pixels
};

// Every cell's levels for the geometry, and (when asked) the residuals.
CellFit SolveCells(const Pixels& g, const CameraModel& camera, const Geometry& geo, const Layout& l,
                   bool residuals);

// One bin's cost, sum over images of w (residual sum of squares) / sigma^2, with the outline
// moved outward by `offset`; `pixels` are indices into g. `levels` (may be null) gets each
// image's levels.
double BinCost(const Pixels& g, const CameraModel& camera, const Geometry& geo,
               const std::vector<int>& pixels, double band, double offset, const Weights& w,
               int bin, std::vector<Levels>* levels);

}  // namespace ptm::lights::rim
