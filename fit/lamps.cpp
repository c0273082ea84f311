#include "fit/lamps.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "capture/base/error.h"

namespace ptm {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxTilePx = 1024;  // Tiles larger than this gain nothing (one SVD per 1 MP).
}  // namespace

void PlaceLampsOnDome(double radius_px, const Eigen::Vector3d& from, FitLights* lights) {
  lights->positions.resize(lights->size());
  for (size_t i = 0; i < lights->size(); ++i) {
    if (lights->positions[i]) continue;
    const Eigen::Vector3d& l = lights->directions[i];
    const double b = from.dot(l),
                 t = -b + std::sqrt(b * b - from.squaredNorm() + radius_px * radius_px);
    lights->positions[i] = from + t * l;
    lights->directions[i] = lights->positions[i]->normalized();
  }
}

Eigen::Vector3d PlanePoint(double x, double y, cv::Size size, double height) {
  return {x - (size.width - 1) / 2.0, (size.height - 1) / 2.0 - y, height};
}

bool FitLights::Near() const {
  return std::any_of(positions.begin(), positions.end(), [](const auto& p) { return p.has_value(); });
}

bool FitLights::Uniform() const { return !Near(); }

void FitLights::Check(const std::vector<std::string>& names) const {
  if (!positions.empty() && positions.size() != directions.size())
    throw InputError(std::to_string(directions.size()) + " lights but " + std::to_string(positions.size()) +
                     " light positions");
  if (!power.empty() && power.size() != directions.size())
    throw InputError(std::to_string(directions.size()) + " lights but " + std::to_string(power.size()) + " powers");
  auto name = [&](size_t i) { return i < names.size() ? names[i] : "image " + std::to_string(i); };
  for (size_t i = 0; i < positions.size(); ++i)
    if (positions[i] && !(positions[i]->z() > surface_height_px && positions[i]->allFinite()))
      throw InputError(name(i), "its lamp is not above the surface (z " + std::to_string(positions[i]->z()) +
                                    " px, the surface at " + std::to_string(surface_height_px) + " px)");
  for (size_t i = 0; i < power.size(); ++i)
    if (!(power[i] > 0 && std::isfinite(power[i]))) throw InputError(name(i), "its power must be positive and finite");
}

LampSample SeeLamp(const FitLights& lights, size_t i, double x, double y, cv::Size size) {
  return SeeLampFrom(lights, i, PlanePoint(x, y, size, lights.surface_height_px));
}

LampSample SeeLampFrom(const FitLights& lights, size_t i, const Eigen::Vector3d& point) {
  LampSample s;
  if (lights.positions.empty() || !lights.positions[i]) {
    s.direction = lights.directions[i];
    s.irradiance = lights.Power(i);
    return s;
  }
  const Eigen::Vector3d& lamp = *lights.positions[i];
  const Eigen::Vector3d centre(0, 0, lights.surface_height_px);
  const Eigen::Vector3d d = lamp - point;
  const double d2 = d.squaredNorm();
  s.direction = d / std::sqrt(d2);
  s.irradiance = lights.Power(i) * (lamp - centre).squaredNorm() / d2;
  return s;
}

void InverseIrradianceRow(const FitLights& lights, size_t i, int y, int x0, int x1, cv::Size size, float* out) {
  const float inv_power = static_cast<float>(1 / lights.Power(i));
  if (lights.positions.empty() || !lights.positions[i]) {
    std::fill(out, out + (x1 - x0), inv_power);
    return;
  }
  const Eigen::Vector3d& lamp = *lights.positions[i];
  const Eigen::Vector3d centre(0, 0, lights.surface_height_px);
  const Eigen::Vector3d p0 = lamp - PlanePoint(0, y, size, lights.surface_height_px);  // Its x shrinks by 1 per column.
  const double yz2 = p0.y() * p0.y() + p0.z() * p0.z();
  const double scale = 1 / (lights.Power(i) * (lamp - centre).squaredNorm());
  for (int x = x0; x < x1; ++x) {
    const double dx = p0.x() - x;
    out[x - x0] = static_cast<float>((dx * dx + yz2) * scale);
  }
}

LightTiles::LightTiles(const FitLights& lights, cv::Size size, double tolerance_deg)
    : lights_(&lights), size_(size) {
  tile_px_ = std::max(size.width, size.height);
  if (lights.Near()) {
    // The nearest any lamp comes to the image's rectangle on the surface.
    double nearest = std::numeric_limits<double>::infinity();
    const double hw = (size.width - 1) / 2.0, hh = (size.height - 1) / 2.0;
    for (const auto& p : lights.positions) {
      if (!p) continue;
      const double dx = std::max(0.0, std::abs(p->x()) - hw), dy = std::max(0.0, std::abs(p->y()) - hh);
      nearest = std::min(nearest, std::sqrt(dx * dx + dy * dy + std::pow(p->z() - lights.surface_height_px, 2)));
    }
    // A pixel centre is at most (t - 1) / sqrt(2) from its tile's centre, t the tile's side.
    const double t = 1 + std::sqrt(2.0) * (tolerance_deg * kPi / 180) * nearest;
    tile_px_ = std::clamp(static_cast<int>(std::floor(t)), 1, std::min(kMaxTilePx, tile_px_));
    max_error_deg_ = (tile_px_ - 1) / std::sqrt(2.0) / nearest * 180 / kPi;
  }
  cols_ = (size.width + tile_px_ - 1) / tile_px_;
  rows_ = (size.height + tile_px_ - 1) / tile_px_;
}

cv::Point2d LightTiles::Centre(int tx, int ty) const {
  return {(tx * tile_px_ + std::min(size_.width, (tx + 1) * tile_px_) - 1) / 2.0,
          (ty * tile_px_ + std::min(size_.height, (ty + 1) * tile_px_) - 1) / 2.0};
}

std::vector<Eigen::Vector3d> LightTiles::DirectionsAt(int tx, int ty) const {
  const cv::Point2d c = Centre(tx, ty);
  std::vector<Eigen::Vector3d> d(lights_->size());
  for (size_t i = 0; i < d.size(); ++i) d[i] = SeeLamp(*lights_, i, c.x, c.y, size_).direction;
  return d;
}

TileSolve SolveTile(Basis basis, const std::vector<Eigen::Vector3d>& directions, const LightSolveOptions& options) {
  TileSolve t;
  t.solve = SolveLights(basis, directions, options);
  const int n = static_cast<int>(directions.size()), terms = BasisTerms(basis);
  t.pinv_cols.resize(static_cast<size_t>(n) * terms);
  t.design_cols.resize(t.pinv_cols.size());
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < terms; ++k) {
      t.pinv_cols[i * terms + k] = static_cast<float>(t.solve.pinv(k, i));
      t.design_cols[i * terms + k] = static_cast<float>(t.solve.design(i, k));
    }
  return t;
}

}  // namespace ptm
