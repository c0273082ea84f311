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
  int passes = 5;                  // Rays recast around each new fit (the first rough, then fine).
  // > 0: a trusted guess (a hint): the first pass fits the circle by Tukey-weighted least
  // squares started at the guess, so edge points farther than this from it (a stand, a
  // reflected edge inside a chrome ball, a table edge behind) carry no weight; 0: Kasa's fit
  // with points beyond three robust deviations dropped. The later passes are always Tukey fits
  // from the last circle.
  double anchor_scale_px = 0;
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
  int rays_inside = 0;                 // Rays of the last pass whose profile lies in the image.
  std::string composite;
};

// Edge points of `composite` near the circle `geom`: one per ray, about one ray per pixel of
// circumference, from the profile within `search_px` of the circle by `method`. Rays leaving the
// composite and rays with too little contrast are skipped. `contrast` (may be null) gets the
// median step; `rays_inside` (may be null) the number of rays whose profile lies in the
// composite.
std::vector<Eigen::Vector2d> FindEdgePoints(const Composite& composite, const Eigen::Vector3d& geom,
                                            double search_px, EdgeMethod method,
                                            const OutlineOptions& options, double* contrast,
                                            int* rays_inside = nullptr);

// The circle through `points` in closed form (Kasa's algebraic fit in centred coordinates),
// each point weighted by `weights` when given (same length). Throws NumericalError for fewer
// than three (weighted) points or collinear points.
Eigen::Vector3d FitCircleAlgebraic(const std::vector<Eigen::Vector2d>& points,
                                   const std::vector<double>& weights = {});

// Tukey-biweight circle fit started at `start`: points farther than `scale` px from the current
// circle carry no weight, so a minority of edges from other things cannot pull it. Returns the
// circle; `kept` gets the points within `scale` of it. Throws NumericalError as
// FitCircleAlgebraic does.
Eigen::Vector3d FitCircleAnchored(const std::vector<Eigen::Vector2d>& points,
                                  const Eigen::Vector3d& start, double scale,
                                  std::vector<Eigen::Vector2d>* kept);

// The circle through three of `points` that the most of them agree with: the least median of
// |distance from the circle|, over a fixed set of well-spread triples, starting from `near`
// (circles more than a quarter of its radius from it are not considered). `median_residual`
// gets that median. A displaced minority of the rim (up to nearly half) cannot pull it.
Eigen::Vector3d LeastMedianCircle(const std::vector<Eigen::Vector2d>& points,
                                  const Eigen::Vector3d& near, double* median_residual);

// The least step across a rim that counts, for `composite` (full scale 1) of an image of
// `depth`: six robust deviations of its noise (from neighbouring pixels' differences), at
// least 1.5 quantisation steps of the depth, at most `ceiling`. A rim only a few levels above a
// black background is then found where a fixed threshold would miss it.
double RimContrastThreshold(const cv::Mat& composite, int depth, double ceiling);

// Passes of FindEdgePoints and FitCircleAlgebraic from the guess, with outliers beyond three
// robust standard deviations removed; uses whichever composite shows the rim more clearly.
// Throws InputError when fewer than 12 edge points are found.
OutlineFit FitOutline(const std::vector<Composite>& composites, const Eigen::Vector3d& guess,
                      const OutlineOptions& options);

// Robust standard deviation: 1.4826 times the median absolute deviation from the median.
double RobustSigma(std::vector<double> values);

}  // namespace ptm::lights
