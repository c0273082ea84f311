// The sphere's outline: sub-pixel edge points along rays from the centre and a circle fitted
// to them in closed form.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ptm::lights {

// A composite (median or maximum over the images) of the region around a sphere: CV_32F, its
// top-left pixel at `offset` in image pixels.
struct Composite {
  cv::Mat image;
  cv::Point offset{0, 0};
  std::string name;  // "median" | "max"
};

struct OutlineOptions {
  double search_px = 6;        // First pass: edges looked for within this distance of the guess.
  double min_contrast = 0.02;  // Least step across the rim (full scale 1).
  double relative_contrast = 0.2;  // Rays whose step is below this share of the median are dropped.
  double fine_search_px = 3;       // Later passes: +- this about the last fit.
  int passes = 3;                  // Rays recast around each new fit (the first rough, then fine).
};

enum class EdgeMethod {
  kCrossing,  // Rough: the steepest halfway crossing within the search (tolerates a poor guess).
  kArea,      // Fine: the area under the normalised profile (unbiased; edge within search/2).
};

struct OutlineFit {
  Eigen::Vector3d geom{0, 0, 0};       // {cx, cy, r}, pixels.
  std::vector<Eigen::Vector2d> edges;  // The points of the last pass, outliers removed.
  double rms_px = 0;                   // Their RMS distance from the circle.
  double contrast = 0;                 // Median step across the rim.
  std::string composite;
};

// Edge points of `composite` near the circle `geom`: one per ray, about one ray per pixel of
// circumference, from the profile within `search_px` of the circle by `method`. Rays leaving the
// composite and rays with too little contrast are skipped. `contrast` (may be null) gets the
// median step.
std::vector<Eigen::Vector2d> FindEdgePoints(const Composite& composite, const Eigen::Vector3d& geom,
                                            double search_px, EdgeMethod method,
                                            const OutlineOptions& options, double* contrast);

// The circle through `points` in closed form (Kasa's algebraic fit in centred coordinates).
// Throws NumericalError for fewer than three points or collinear points.
Eigen::Vector3d FitCircleAlgebraic(const std::vector<Eigen::Vector2d>& points);

// Passes of FindEdgePoints and FitCircleAlgebraic from the guess, with outliers beyond three
// robust standard deviations removed; uses whichever composite shows the rim more clearly.
// Throws InputError when fewer than 12 edge points are found.
OutlineFit FitOutline(const std::vector<Composite>& composites, const Eigen::Vector3d& guess,
                      const OutlineOptions& options);

// Robust standard deviation: 1.4826 times the median absolute deviation from the median.
double RobustSigma(std::vector<double> values);

}  // namespace ptm::lights
