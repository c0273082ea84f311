#include "lights/refine.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "lights/outline.h"

namespace ptm::lights {
namespace {

// A lens blur (the rim's measured spread) above this is part of the lobe's model (px).
constexpr double kLensBlurPx = 0.5;
constexpr int kLobe = 6;  // {A, b, log k, d}: d the diffuse shading's light times albedo.
using LobeVec = Eigen::Matrix<double, kLobe, 1>;

// Where a pixel's value is sampled, per axis: the pixel's box (s points evenly over it, equal
// weights) or, under a lens's blur, the box and the blur's Gaussian together as one Gaussian of
// variance sigma^2 + 1/12, by five Gauss-Hermite points. Three (0 and +-sqrt(3 v)) put a lamp
// smaller than a pixel at points 1.8 px apart behind a 1 px blur, a lumpy model whose highlight
// clung to the pixel grid: five took small_spheres through a blur from 0.156 to 0.084 degrees
// (bench/lights_seeds.sh, 8 seeds; pooled err / sigma 1.16 -> 1.05).
struct Sampling {
  std::vector<double> offsets, weights;
};

Sampling MakeSampling(int supersample, double blur_px) {
  Sampling s;
  if (blur_px < kLensBlurPx) {
    for (int i = 0; i < supersample; ++i) {
      s.offsets.push_back((i + 0.5) / supersample - 0.5);
      s.weights.push_back(1.0 / supersample);
    }
    return s;
  }
  // The probabilists' Gauss-Hermite rule of five points (nodes in deviations, weights sum 1).
  constexpr double kNodes[] = {-2.856970013872806, -1.355626179974266, 0, 1.355626179974266,
                               2.856970013872806};
  constexpr double kWeights[] = {0.011257411327721, 0.222075922005613, 0.533333333333333,
                                 0.222075922005613, 0.011257411327721};
  const double sd = std::sqrt(blur_px * blur_px + 1.0 / 12);
  for (int i = 0; i < 5; ++i) s.offsets.push_back(kNodes[i] * sd), s.weights.push_back(kWeights[i]);
  return s;
}

struct HighlightPixelCost {
  const CameraModel* camera;
  double x, y, value;
  bool saturated;
  double saturation;
  const Sampling* sampling;
  const double* inv_sigma;

  template <typename T>
  bool operator()(const T* geom, const T* light, const T* lobe, T* residual) const {
    using std::exp;
    using std::sqrt;
    Vec3<T> l(light[0], light[1], light[2]);
    l /= sqrt(l.squaredNorm());
    const T sharpness = exp(lobe[2]);
    T sum(0), shading(0);
    Vec3<T> n, v;
    // Orthographic: the view vector, and so the half vector, is the same at every sub-sample.
    const bool fixed_view = !camera->perspective();
    Vec3<T> h = l + Vec3<T>(T(0), T(0), T(1));
    h /= sqrt(h.squaredNorm());
    const std::vector<double>& at = sampling->offsets;
    for (size_t i = 0; i < at.size(); ++i) {
      for (size_t j = 0; j < at.size(); ++j) {
        const T weight(sampling->weights[i] * sampling->weights[j]);
        SurfaceAt(*camera, geom, T(x + at[j]), T(y + at[i]), &n, &v);
        if (!fixed_view) {
          h = l + v;
          h /= sqrt(h.squaredNorm());
        }
        sum += weight * exp(sharpness * (n.dot(h) - T(1)));
        const T lambert = n.x() * lobe[3] + n.y() * lobe[4] + n.z() * lobe[5];
        if (lambert > T(0)) shading += weight * lambert;
      }
    }
    // A white ball's diffuse shading, ambient + max(0, n . d), slopes under its highlight (a
    // constant there moves the lobe toward the lit side); d is 0 on dark and chrome balls.
    const T model = lobe[1] + shading + lobe[0] * sum;
    if (saturated)
      residual[0] = model < T(saturation) ? (model - T(saturation)) * *inv_sigma : T(0);
    else
      residual[0] = (model - T(value)) * *inv_sigma;
    return true;
  }
};

ceres::LossFunction* MakeLoss(const RefineOptions& o) {
  if (o.loss == "huber") return new ceres::HuberLoss(o.loss_scale);
  if (o.loss == "cauchy") return new ceres::CauchyLoss(o.loss_scale);
  return nullptr;
}

// Everything the ceres::Problem points into; it must outlive the problem.
struct State {
  Eigen::Vector3d geom;
  std::vector<Eigen::Vector3d> lights;
  std::vector<LobeVec> lobes;
  double inv_pixel_sigma = 100;
  Sampling sampling;
  std::vector<std::pair<size_t, HighlightPixelCost>> pixels;  // Image index, copy of the cost.
  std::vector<bool> used;  // Whether image k's blocks are in the problem (it had window pixels).
};

// The highlight window of image k: pixels within a few blob radii of the centroid, inside
// the disc by the rim margin.
void AddHighlight(const RefineProblem& p, size_t k, State& s, ceres::Problem& problem,
                  const RefineOptions& o) {
  const RefineImage& im = p.images[k];
  const double w = std::clamp(2.5 * im.blob_radius_px + 2, 3.0, 0.5 * p.geom.z());
  const double inner = std::max(0.0, p.geom.z() - p.rim_margin_px);
  const cv::Mat& g = *im.grey;
  for (int r = 0; r < g.rows; ++r) {
    const double y = r + im.offset.y;
    if (std::abs(y - im.centroid_px.y()) > w) continue;
    for (int c = 0; c < g.cols; ++c) {
      const double x = c + im.offset.x;
      if ((Eigen::Vector2d(x, y) - im.centroid_px).norm() > w) continue;
      if ((Eigen::Vector2d(x, y) - p.geom.head<2>()).norm() >= inner) continue;
      const double value = g.at<float>(r, c);
      if (!std::isfinite(value)) continue;  // Not valid (the image's mask).
      // Saturated in every image (a window's reflection): it says nothing of the highlight.
      if (im.median && im.median->at<float>(r, c) >= p.saturation) continue;
      auto* cost = new HighlightPixelCost{
          &p.camera,         x, y, value, value >= p.saturation, p.saturation, &s.sampling,
          &s.inv_pixel_sigma};
      s.pixels.emplace_back(k, *cost);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<HighlightPixelCost, 1, 3, 3, kLobe>(cost), MakeLoss(o),
          s.geom.data(), s.lights[k].data(), s.lobes[k].data());
      s.used[k] = true;
    }
  }
  if (!s.used[k]) return;
  problem.SetManifold(s.lights[k].data(), new ceres::SphereManifold<3>());
  problem.SetParameterLowerBound(s.lobes[k].data(), 0, 1e-4);
  problem.SetParameterLowerBound(s.lobes[k].data(), 2, std::log(2.0));
  problem.SetParameterUpperBound(s.lobes[k].data(), 2, std::log(1e6));
  if (!p.diffuse_background)  // The shading held at 0: a constant background.
    problem.SetManifold(s.lobes[k].data(), new ceres::SubsetManifold(kLobe, {3, 4, 5}));
}

// The starting lobe: height from the peak (more when clipped), sharpness from the blob's size
// in normal space (exp(-k theta^2 / 2) = 1/4 at the quarter-peak radius).
LobeVec StartLobe(const RefineProblem& p, const RefineImage& im) {
  const Eigen::Vector3d n = (im.light + Eigen::Vector3d::UnitZ()).normalized();
  const double theta = std::max(1e-3, im.blob_radius_px / (p.geom.z() * std::max(0.2, n.z())));
  const double k = std::clamp(2 * std::log(4.0) / (theta * theta), 4.0, 5e5);
  LobeVec lobe;
  lobe << std::max(1e-3, im.peak * (im.saturated ? 1.5 : 1.0)), im.background, std::log(k),
      p.diffuse_background ? (im.diffuse.norm() > 0 ? im.diffuse : Eigen::Vector3d(0, 0, 1e-4))
                           : Eigen::Vector3d::Zero();
  return lobe;
}

// A highlight whose quarter-peak area is under a pixel's disc does not resolve its lobe's size.
constexpr double kResolvedBlobPx = 1.0;

// Unresolved highlights (a dim one, a few codes above black: its quarter-peak area one pixel)
// start from the median sharpness of the sphere's resolved ones, the ball's own material.
// From their blob alone the lobe starts many times too sharp, and the fit shrinks it to
// nothing, leaving the light undetermined (a 5% shadow: 84-176 deg off, a NaN deviation).
void ShareSharpness(const RefineProblem& p, std::vector<LobeVec>* lobes) {
  std::vector<double> resolved;
  for (size_t k = 0; k < p.images.size(); ++k)
    if (p.images[k].blob_radius_px >= kResolvedBlobPx) resolved.push_back((*lobes)[k][2]);
  if (resolved.empty()) return;
  const auto mid = resolved.begin() + static_cast<long>(resolved.size() / 2);
  std::nth_element(resolved.begin(), mid, resolved.end());
  for (size_t k = 0; k < p.images.size(); ++k)
    if (p.images[k].blob_radius_px < kResolvedBlobPx) (*lobes)[k][2] = *mid;
}

// Re-estimates the highlight pixels' deviation robustly from their current residuals.
void ReweightPixels(const RefineProblem& p, State& s) {
  std::vector<double> px;
  const double one = 1;
  for (const auto& [k, cost] : s.pixels) {
    if (cost.saturated) continue;
    HighlightPixelCost unit = cost;
    unit.inv_sigma = &one;
    double r = 0;
    unit(s.geom.data(), s.lights[k].data(), s.lobes[k].data(), &r);
    px.push_back(r);
  }
  if (!px.empty()) s.inv_pixel_sigma = 1 / std::max(p.pixel_sigma_floor, RobustSigma(px));
}

ceres::Solver::Options SolverOptions(const RefineOptions& o) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = o.threads;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  return so;
}

// The light's largest deviation (degrees) from its image's information `info` (light, then
// lobe) and the sandwich's `meat` (zero: F alone); NaN, and `ok` false, when F does not
// determine the light.
double LightDeviation(const Eigen::Vector3d& light,
                      const Eigen::Matrix<double, 3 + kLobe, 3 + kLobe>& info,
                      const Eigen::Matrix<double, 3 + kLobe, 3 + kLobe>& meat, bool* ok) {
  constexpr int n = 2 + kLobe;
  // The light's two tangent directions (the cost normalises it: along it nothing changes).
  const Eigen::Vector3d l = light.normalized();
  const Eigen::Vector3d a = l.unitOrthogonal(), b = l.cross(a);
  Eigen::Matrix<double, 3 + kLobe, n> basis = Eigen::Matrix<double, 3 + kLobe, n>::Zero();
  basis.block<3, 1>(0, 0) = a, basis.block<3, 1>(0, 1) = b;
  basis.block<kLobe, kLobe>(3, 2).setIdentity();
  const Eigen::Matrix<double, n, n> f = basis.transpose() * info * basis;
  const double scale = std::max(1e-300, f.diagonal().maxCoeff());
  // A pseudo-inverse of F: the lobe's undetermined directions carry nothing.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, n, n>> eig(f);
  Eigen::Matrix<double, n, 1> inverse = Eigen::Matrix<double, n, 1>::Zero();
  for (int i = 0; i < n; ++i)
    if (eig.eigenvalues()[i] > 1e-12 * scale) inverse[i] = 1 / eig.eigenvalues()[i];
  const Eigen::Matrix<double, n, n> pinv =
      eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
  // The light must be determined: its block of F, less what the lobe explains, positive.
  const Eigen::Matrix<double, kLobe, kLobe> lobe = f.bottomRightCorner<kLobe, kLobe>();
  const Eigen::Matrix<double, kLobe, kLobe> lobe_pinv =
      lobe.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::Matrix2d schur = f.topLeftCorner<2, 2>() - f.topRightCorner<2, kLobe>() * lobe_pinv *
                                                              f.bottomLeftCorner<kLobe, 2>();
  if (!(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(schur).eigenvalues()[0] > 1e-12 * scale)) {
    *ok = false;
    return std::nan("");
  }
  double variance =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(schur.inverse()).eigenvalues()[1];
  const Eigen::Matrix<double, n, n> sandwich = pinv * (basis.transpose() * meat * basis) * pinv;
  const Eigen::Matrix2d robust = sandwich.topLeftCorner<2, 2>();
  variance =
      std::max(variance, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(robust).eigenvalues()[1]);
  return std::sqrt(variance) * 180 / std::numbers::pi;
}

// Per light: the largest standard deviation its highlight leaves, in degrees. With the geometry
// held, each image's light and lobe are a problem of their own, so each gets its own
// information matrix F = sum of w J^T J over its pixels (J from the cost itself in jets, w the
// loss's weight rho'(r^2)), the lobe eliminated by its Schur complement. A lobe direction the
// pixels do not determine (a chrome ball's clipped lamp says nothing of its height) carries no
// information about the light either (F is positive semi-definite), so it is dropped by a
// pseudo-inverse; a light the pixels do not determine gets NaN, for that image only.
//
// F assumes the model is right and the pixels' errors independent. Where the lobe does not
// match (a chrome ball's lamp disc, a blurred or tone-mapped highlight) the residuals are
// larger and correlated over the blob, and the light is less certain than F says. So the
// covariance is also estimated by the sandwich F+ M F+, M the sum over blocks of the window
// (squares of the blob's radius) of each block's score (sum of w r J) times its transpose,
// scaled by G / (G - p) for G blocks and p parameters; the larger of the two is kept.
void Covariances(const RefineProblem& p, const State& s, const RefineOptions& o,
                 RefineResult* out) {
  using Jet = ceres::Jet<double, 3 + kLobe>;
  using Vec = Eigen::Matrix<double, 3 + kLobe, 1>;
  using Mat = Eigen::Matrix<double, 3 + kLobe, 3 + kLobe>;
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(o));
  std::vector<Mat> info(s.lights.size(), Mat::Zero());
  std::vector<std::map<std::pair<int, int>, Vec>> blocks(s.lights.size());
  // Per image: sum of psi^2 = (w r)^2, of the weights w, and the count (Huber's scale).
  std::vector<double> psi2(s.lights.size(), 0.0), weights(s.lights.size(), 0.0),
      count(s.lights.size(), 0.0);
  const Jet geom[3] = {Jet(s.geom[0]), Jet(s.geom[1]), Jet(s.geom[2])};
  for (const auto& [k, cost] : s.pixels) {
    Jet light[3], lobe[kLobe], residual;
    for (int i = 0; i < 3; ++i) light[i] = Jet(s.lights[k][i], i);
    for (int i = 0; i < kLobe; ++i)
      lobe[i] = i < 3 || p.diffuse_background ? Jet(s.lobes[k][i], 3 + i) : Jet(s.lobes[k][i]);
    cost(geom, light, lobe, &residual);
    double rho[3] = {0, 1, 0};
    if (loss) loss->Evaluate(residual.a * residual.a, rho);
    info[k] += rho[1] * residual.v * residual.v.transpose();
    psi2[k] += std::pow(rho[1] * residual.a, 2), weights[k] += rho[1], count[k] += 1;
    const double side = std::max(2.0, std::round(p.images[k].blob_radius_px));
    const std::pair<int, int> block(static_cast<int>(std::floor(cost.x / side)),
                                    static_cast<int>(std::floor(cost.y / side)));
    auto [it, fresh] = blocks[k].try_emplace(block, Vec::Zero());
    it->second += rho[1] * residual.a * residual.v;
  }
  out->uncertainty_deg.assign(s.lights.size(), std::nan(""));
  out->covariance_ok = true;
  for (size_t k = 0; k < s.lights.size(); ++k) {
    if (!s.used[k]) continue;
    Mat meat = Mat::Zero();
    for (const auto& [where, score] : blocks[k]) meat += score * score.transpose();
    const double g = static_cast<double>(blocks[k].size());
    if (g > kLobe + 4)
      meat *= g / (g - kLobe - 2);
    else
      meat.setZero();  // Too few blocks to say more than F does.
    // Residuals larger than the pixels' noise (a lobe that does not match: JPEG's ringing
    // about a clipped lamp) leave the light as much less certain: the information is divided
    // by Huber's scale of the residuals, (sum psi^2 / (n - p)) / (sum w / n), when above 1.
    const double reduced = psi2[k] / std::max(1.0, count[k] - (2 + kLobe)) /
                           std::max(1e-12, weights[k] / std::max(1.0, count[k]));
    const double deg =
        LightDeviation(s.lights[k], info[k] / std::max(1.0, reduced), meat, &out->covariance_ok);
    out->uncertainty_deg[k] = deg;
  }
}

}  // namespace

// A 0.02 px rim error on a 150 px ball is 0.015 degrees, ten times what the highlight's pixels
// leave.
double GeometryVariance(const CameraModel& camera, const Eigen::Vector3d& geom,
                        const Eigen::Matrix3d& geom_covariance, const Eigen::Vector3d& light) {
  const Eigen::Vector2d px = HighlightPixel(camera, geom, light);
  Eigen::Matrix3d jacobian;
  constexpr double kStepPx = 1e-3;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = geom, minus = geom;
    plus[k] += kStepPx, minus[k] -= kStepPx;
    jacobian.col(k) =
        (MirrorDirection(camera, plus, px) - MirrorDirection(camera, minus, px)) / (2 * kStepPx);
  }
  const Eigen::Matrix3d c = jacobian * geom_covariance * jacobian.transpose();
  return std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c).eigenvalues().maxCoeff());
}

namespace {

// The variance (rad^2, worst axis) a saturated highlight's pixels leave beyond what the fit's
// information says, when its flank is under a pixel wide (a chrome ball's lamp: a disc of
// radiance far above full scale). Then only where its boundary's pixels saturate places it:
// each boundary pixel is in or out, an error uniform over a pixel (variance 1/12), and the
// centroid of a disc of R px so quantised is off by 1 / sqrt(12 pi R) px on each axis. A
// broad lobe's flank is sampled by many unsaturated pixels the model fits, and adds nothing.
double SaturationVariance(const RefineProblem& p, const RefineImage& im,
                          const Eigen::Vector3d& light, const LobeVec& lobe) {
  if (im.saturated_px <= 0 || !std::isfinite(p.saturation)) return 0;
  const double height = lobe[0], k = std::exp(lobe[2]), level = p.saturation - lobe[1];
  if (!(level > 0) || !(height > level)) return 0;
  // Normal angles where the lobe falls to the saturation level and to a tenth of it.
  const double at_saturation = std::sqrt(2 * std::log(height / level) / k);
  const double at_tenth = std::sqrt(2 * std::log(10 * height / level) / k);
  if ((at_tenth - at_saturation) * p.geom.z() >= 1) return 0;
  const double radius = std::max(0.5, std::sqrt(im.saturated_px / std::numbers::pi));
  const double sigma_px = 1 / std::sqrt(12 * std::numbers::pi * radius);
  // The light's change per pixel of its highlight, along the worst image axis.
  const Eigen::Vector2d px = HighlightPixel(p.camera, p.geom, light);
  Eigen::Matrix<double, 3, 2> jacobian;
  for (int a = 0; a < 2; ++a) {
    Eigen::Vector2d step = Eigen::Vector2d::Zero();
    step[a] = 0.05;
    jacobian.col(a) = (MirrorDirection(p.camera, p.geom, px + step) -
                       MirrorDirection(p.camera, p.geom, px - step)) /
                      0.1;
  }
  const Eigen::Matrix3d c = sigma_px * sigma_px * jacobian * jacobian.transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c).eigenvalues().maxCoeff();
}

}  // namespace

RefineResult RefineSphere(const RefineProblem& p, const RefineOptions& o) {
  State s;
  s.geom = p.geom;
  for (const RefineImage& im : p.images) {
    s.lights.push_back(im.light.normalized());
    s.lobes.push_back(StartLobe(p, im));
  }
  ShareSharpness(p, &s.lobes);
  s.inv_pixel_sigma = 1 / std::max(p.pixel_sigma_floor, p.pixel_sigma);
  s.used.assign(p.images.size(), false);
  s.sampling = MakeSampling(o.supersample, p.blur_px);
  RefineResult out;
  const auto t0 = std::chrono::steady_clock::now();
  // The geometry is the rim's (rim_model.h), held: a highlight model that does not match (a
  // chrome ball's lamp disc, flare) cannot pull the sphere.
  out.geom_covariance = p.geom_covariance;
  ceres::Problem problem;
  for (size_t k = 0; k < p.images.size(); ++k) AddHighlight(p, k, s, problem, o);
  if (problem.HasParameterBlock(s.geom.data())) problem.SetParameterBlockConstant(s.geom.data());
  ceres::Solver::Summary first, second;
  if (problem.NumResidualBlocks() > 0) {
    ceres::Solve(SolverOptions(o), &problem, &first);
    ReweightPixels(p, s);
    ceres::Solve(SolverOptions(o), &problem, &second);
  } else {
    first.termination_type = second.termination_type = ceres::CONVERGENCE;
  }
  out.seconds_solve = SecondsSince(t0);
  if (!first.IsSolutionUsable() || !second.IsSolutionUsable())
    throw NumericalError("lights: the sphere refinement failed: " +
                         (second.IsSolutionUsable() ? first.message : second.message));
  out.usable = true;
  out.iterations += static_cast<int>(first.iterations.size() + second.iterations.size());
  out.initial_cost = first.initial_cost;
  out.final_cost = second.final_cost;
  out.residuals = second.num_residuals;
  out.report = second.BriefReport();
  out.pixel_sigma = 1 / s.inv_pixel_sigma;
  const auto t1 = std::chrono::steady_clock::now();
  Covariances(p, s, o, &out);
  for (size_t k = 0; k < s.lights.size(); ++k) {
    const double deg = 180 / std::numbers::pi;
    const double u = out.uncertainty_deg[k] / deg;
    if (s.used[k] && std::isfinite(u))
      out.uncertainty_deg[k] =
          std::sqrt(u * u + GeometryVariance(p.camera, s.geom, out.geom_covariance, s.lights[k]) +
                    SaturationVariance(p, p.images[k], s.lights[k], s.lobes[k])) *
          deg;
  }
  out.seconds_covariance = SecondsSince(t1);
  out.geom = s.geom;
  out.refined = s.used;
  for (size_t k = 0; k < s.lights.size(); ++k) {
    out.lights.push_back(s.lights[k].normalized());
    out.lobes.emplace_back(s.lobes[k][0], s.lobes[k][1], std::exp(s.lobes[k][2]));
  }
  return out;
}

}  // namespace ptm::lights
