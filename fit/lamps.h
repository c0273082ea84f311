// What each pixel sees of each image's lamp (docs/fit.md, "Near lamps and flash power").
//
// A distant light is one direction for every pixel. A lamp at a finite position gives each
// pixel its own direction and an irradiance that falls off as 1 / r^2; a flash gives each image
// its own power. The model stays directional: the fit divides each sample by its irradiance
// (relative to the centre point, so a distant lamp of power 1 changes nothing) and fits it at
// its own direction. Frames: object frame, pixels; a pixel (column x, row y) of a w x h image is
// the point (x - (w - 1) / 2, (h - 1) / 2 - y, surface_height_px) (docs/formats.md).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "model/light_solve.h"

namespace ptm {

struct FitLights {
  std::vector<Eigen::Vector3d> directions;  // Per image, unit, object frame (at the centre point when near).
  // Per image, the lamp's position when known (object frame, pixels about the centre point);
  // empty when every light is distant.
  std::vector<std::optional<Eigen::Vector3d>> positions;
  std::vector<double> power;      // Per image relative power (empty: all 1).
  double surface_height_px = 0;   // Height of the fitted surface above the positions' plane.

  size_t size() const { return directions.size(); }
  bool Near() const;              // Some image has a position.
  bool Uniform() const;           // Every pixel sees every image alike (distant, any power).
  bool UnitIrradiance() const { return Uniform() && power.empty(); }  // Samples enter as they are.
  double Power(size_t i) const { return power.empty() ? 1.0 : power[i]; }
  // Throws InputError when the sizes disagree or a value is not physical (a lamp at or behind
  // the surface, a power that is not positive and finite), naming the image by `names[i]`
  // when given.
  void Check(const std::vector<std::string>& names = {}) const;
};

// Image i's lamp from the pixel (x, y) of a `size` image: unit direction and irradiance
// relative to the centre point at power 1.
struct LampSample {
  Eigen::Vector3d direction;
  double irradiance = 1;
};
LampSample SeeLamp(const FitLights& lights, size_t i, double x, double y, cv::Size size);
// The same from a point in the positions' frame (pixels about the centre point, y up).
LampSample SeeLampFrom(const FitLights& lights, size_t i, const Eigen::Vector3d& point);

// Gives each light without a position one on a dome of `radius_px` centred on the plane's
// centre point: where the ray along its direction from `from` (the sphere that measured it,
// or the centre point) meets the dome; its direction becomes the centre point's. relight's
// convention (-3 D: radius = D * width / 2). `from` must lie inside the dome.
void PlaceLampsOnDome(double radius_px, const Eigen::Vector3d& from, FitLights* lights);

// The pixel (x, y) of a `size` image as a point of the positions' frame, at `height` px above
// the plane (docs/formats.md).
Eigen::Vector3d PlanePoint(double x, double y, cv::Size size, double height = 0);

// Square tiles of `tile_px` pixels whose pixels share one light matrix: the directions at the
// tile's centre. The tile is as large as keeps every pixel's direction, for every image, within
// `tolerance_deg` of its tile's (a bound: the angle a step moves a direction is at most the
// step over the lamp's distance); the whole image when the lights are uniform.
class LightTiles {
 public:
  LightTiles(const FitLights& lights, cv::Size size, double tolerance_deg);
  int tile_px() const { return tile_px_; }
  cv::Size size() const { return size_; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  // The centre of tile (tx, ty) (column, row), and the directions there, one per image.
  cv::Point2d Centre(int tx, int ty) const;
  std::vector<Eigen::Vector3d> DirectionsAt(int tx, int ty) const;
  // The bound on any pixel's direction error, in degrees (0 when uniform).
  double max_error_deg() const { return max_error_deg_; }

 private:
  const FitLights* lights_;
  cv::Size size_;
  int tile_px_ = 1, cols_ = 1, rows_ = 1;
  double max_error_deg_ = 0;
};

// Writes 1 / irradiance of image i at pixels [x0, x1) of row y to out[0 .. x1 - x0).
void InverseIrradianceRow(const FitLights& lights, size_t i, int y, int x0, int x1, cv::Size size, float* out);

// A per-tile light matrix with its float columns as the accumulation loops take them
// (pinv_cols[i * terms + k], design_cols[i * terms + k]).
struct TileSolve {
  LightSolve solve;
  std::vector<float> pinv_cols, design_cols;
};
TileSolve SolveTile(Basis basis, const std::vector<Eigen::Vector3d>& directions, const LightSolveOptions& options);

}  // namespace ptm
