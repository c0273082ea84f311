#include "register/turntable_model.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "capture/base/error.h"

namespace ptm::reg {
namespace {
constexpr double kRadPerDeg = std::numbers::pi / 180;
constexpr double kRejectSigmas = 4;  // Evidence further from the fit than this is dropped.
constexpr int kRejectRounds = 2;     // Solve, reject, solve again (at most this many times).

// R(angle) (p - c) + c in pixel coordinates (+angle is counter-clockwise with y up; transform.h).
template <typename T>
void Turn(const T* center, const T& angle_deg, double px, double py, T* out) {
  const T a = angle_deg * T(kRadPerDeg), c = cos(a), s = sin(a);
  const T dx = T(px) - center[0], dy = T(py) - center[1];
  out[0] = c * dx - s * dy + center[0];
  out[1] = s * dx + c * dy + center[1];
}

struct PairResidual {
  double ax, ay, bx, by, inv_sigma;
  template <typename T>
  bool operator()(const T* center, const T* angle_a, const T* angle_b, T* r) const {
    T qa[2], qb[2];
    Turn(center, angle_a[0], ax, ay, qa);
    Turn(center, angle_b[0], bx, by, qb);
    r[0] = (qa[0] - qb[0]) * T(inv_sigma);
    r[1] = (qa[1] - qb[1]) * T(inv_sigma);
    return true;
  }
};

// G (R_c(angle) p) - q, G = rotation by offset[0] degrees about a fixed pivot (the starting
// centre, so the rotation and the shift (offset[1], [2]) are nearly independent) plus the shift.
struct ModelResidual {
  double px, py, qx, qy, inv_sigma, pivot_x, pivot_y;
  template <typename T>
  bool operator()(const T* center, const T* angle, const T* offset, T* r) const {
    T t[2];
    Turn(center, angle[0], px, py, t);
    const T g = offset[0] * T(kRadPerDeg), c = cos(g), s = sin(g);
    const T dx = t[0] - T(pivot_x), dy = t[1] - T(pivot_y);
    r[0] = (c * dx - s * dy + T(pivot_x) + offset[1] - T(qx)) * T(inv_sigma);
    r[1] = (s * dx + c * dy + T(pivot_y) + offset[2] - T(qy)) * T(inv_sigma);
    return true;
  }
};

struct CenterPrior {
  double cx, cy, inv_sigma;
  template <typename T>
  bool operator()(const T* center, T* r) const {
    r[0] = (center[0] - T(cx)) * T(inv_sigma);
    r[1] = (center[1] - T(cy)) * T(inv_sigma);
    return true;
  }
};

ceres::LossFunction* MakeLoss(const TurntableSolveOptions& o) {
  if (o.loss == "cauchy") return new ceres::CauchyLoss(o.loss_scale);
  if (o.loss == "huber") return new ceres::HuberLoss(o.loss_scale);
  return nullptr;
}
// One robust solve of everything given.
TurntableFit SolveOnce(int reference, const Eigen::Vector2d& center_px,
                       const std::vector<double>& angles_deg, const std::vector<PairEvidence>& pairs,
                       const std::vector<ModelEvidence>& to_model,
                       const TurntableSolveOptions& options) {
  const size_t n = angles_deg.size();
  TurntableFit fit;
  fit.center_px = center_px;
  fit.angles_deg = angles_deg;
  fit.angles_deg[static_cast<size_t>(reference)] = 0;
  fit.constrained.assign(n, false);
  fit.rms_px.assign(n, 0);
  double center[2] = {center_px.x(), center_px.y()};
  double offset[3] = {0, 0, 0};
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  double* angles = fit.angles_deg.data();
  for (const PairEvidence& e : pairs) {
    for (size_t k = 0; k < e.pa.size(); ++k)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PairResidual, 2, 2, 1, 1>(new PairResidual{
              e.pa[k].x, e.pa[k].y, e.pb[k].x, e.pb[k].y, 1 / e.sigma_px}),
          MakeLoss(options), center, angles + e.a, angles + e.b);
    if (!e.pa.empty())
      fit.constrained[static_cast<size_t>(e.a)] = fit.constrained[static_cast<size_t>(e.b)] = true;
  }
  bool with_model = false, reference_in_model = false;
  for (const ModelEvidence& e : to_model) {
    for (size_t k = 0; k < e.p.size(); ++k)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ModelResidual, 2, 2, 1, 3>(
              new ModelResidual{e.p[k].x, e.p[k].y, e.q[k].x, e.q[k].y, 1 / e.sigma_px,
                                center_px.x(), center_px.y()}),
          MakeLoss(options), center, angles + e.image, offset);
    if (e.p.empty()) continue;
    fit.constrained[static_cast<size_t>(e.image)] = with_model = true;
    reference_in_model |= e.image == reference;
  }
  if (problem.NumResidualBlocks() == 0) {
    fit.report = "no evidence";
    return fit;
  }
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CenterPrior, 2, 2>(new CenterPrior{
                               center_px.x(), center_px.y(), 1 / options.center_prior_px}),
                           nullptr, center);
  if (problem.HasParameterBlock(angles + reference))
    problem.SetParameterBlockConstant(angles + reference);
  if (options.fix_center) problem.SetParameterBlockConstant(center);
  // Without the reference's own evidence the model frame's offset is not observable.
  if (with_model && !reference_in_model) problem.SetParameterBlockConstant(offset);

  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = std::max(1, options.threads);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  fit.report = summary.BriefReport();
  if (!summary.IsSolutionUsable())
    throw NumericalError("turntable model: Ceres failed: " + summary.message);
  fit.usable = true;
  fit.center_px = {center[0], center[1]};
  fit.model_offset = {offset[0], offset[1], offset[2]};

  // Plain (not robustified) RMS residual of each image's evidence, in pixels.
  std::vector<double> sum(n, 0);
  std::vector<long> count(n, 0);
  for (const PairEvidence& e : pairs)
    for (size_t k = 0; k < e.pa.size(); ++k) {
      double r[2];
      PairResidual{e.pa[k].x, e.pa[k].y, e.pb[k].x, e.pb[k].y, 1}(center, angles + e.a,
                                                                  angles + e.b, r);
      for (int who : {e.a, e.b}) {
        sum[static_cast<size_t>(who)] += r[0] * r[0] + r[1] * r[1];
        ++count[static_cast<size_t>(who)];
      }
    }
  for (const ModelEvidence& e : to_model)
    for (size_t k = 0; k < e.p.size(); ++k) {
      double r[2];
      ModelResidual{e.p[k].x, e.p[k].y, e.q[k].x, e.q[k].y, 1, center_px.x(), center_px.y()}(
          center, angles + e.image, offset, r);
      sum[static_cast<size_t>(e.image)] += r[0] * r[0] + r[1] * r[1];
      ++count[static_cast<size_t>(e.image)];
    }
  for (size_t i = 0; i < n; ++i) fit.rms_px[i] = count[i] ? std::sqrt(sum[i] / count[i]) : 0;
  return fit;
}
}  // namespace

void CheckTurntableOptions(const TurntableSolveOptions& o) {
  if (o.loss != "cauchy" && o.loss != "huber" && o.loss != "none")
    throw UsageError("--loss '" + o.loss + "': cauchy, huber or none");
  if (!(o.loss_scale > 0)) throw UsageError("--loss-scale must be positive");
  if (o.max_iterations < 1) throw UsageError("--turntable-iterations must be at least 1");
}

TurntableFit FitTurntable(int reference, const Eigen::Vector2d& center_px,
                          const std::vector<double>& angles_deg,
                          const std::vector<PairEvidence>& pairs_in,
                          const std::vector<ModelEvidence>& to_model_in,
                          const TurntableSolveOptions& options) {
  // A robust loss still lets a static background pull a little (Cauchy's influence decays
  // slowly); so solve, drop what lies beyond kRejectSigmas of the fit, and solve again.
  std::vector<PairEvidence> pairs = pairs_in;
  std::vector<ModelEvidence> to_model = to_model_in;
  TurntableFit fit = SolveOnce(reference, center_px, angles_deg, pairs, to_model, options);
  for (int round = 0; round < kRejectRounds && fit.usable; ++round) {
    bool dropped = false;
    for (PairEvidence& e : pairs) {
      PairEvidence kept = e;
      kept.pa.clear(), kept.pb.clear();
      for (size_t k = 0; k < e.pa.size(); ++k) {
        double r[2];
        const double center[2] = {fit.center_px.x(), fit.center_px.y()};
        PairResidual{e.pa[k].x, e.pa[k].y, e.pb[k].x, e.pb[k].y, 1 / e.sigma_px}(
            center, &fit.angles_deg[static_cast<size_t>(e.a)], &fit.angles_deg[static_cast<size_t>(e.b)], r);
        if (std::hypot(r[0], r[1]) <= kRejectSigmas) kept.pa.push_back(e.pa[k]), kept.pb.push_back(e.pb[k]);
      }
      dropped |= kept.pa.size() < e.pa.size();
      e = std::move(kept);
    }
    for (ModelEvidence& e : to_model) {
      ModelEvidence kept = e;
      kept.p.clear(), kept.q.clear();
      const double center[2] = {fit.center_px.x(), fit.center_px.y()};
      for (size_t k = 0; k < e.p.size(); ++k) {
        double r[2];
        ModelResidual{e.p[k].x, e.p[k].y, e.q[k].x, e.q[k].y, 1 / e.sigma_px, center_px.x(), center_px.y()}(
            center, &fit.angles_deg[static_cast<size_t>(e.image)], fit.model_offset.data(), r);
        if (std::hypot(r[0], r[1]) <= kRejectSigmas) kept.p.push_back(e.p[k]), kept.q.push_back(e.q[k]);
      }
      dropped |= kept.p.size() < e.p.size();
      e = std::move(kept);
    }
    if (!dropped) break;
    TurntableFit next = SolveOnce(reference, center_px, fit.angles_deg, pairs, to_model, options);
    // An image whose evidence was all rejected keeps its angle from the round before.
    for (size_t i = 0; i < next.angles_deg.size(); ++i)
      if (!next.constrained[i] && fit.constrained[i]) next.angles_deg[i] = fit.angles_deg[i], next.constrained[i] = true;
    fit = next;
  }
  return fit;
}

}  // namespace ptm::reg
