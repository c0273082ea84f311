// The light matrix: one design matrix for all pixels (distant lights), its SVD, and the
// pseudo-inverse every pixel's fit is a product with. Never a blind inverse of A^T A.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "model/basis.h"

namespace ptm {

struct LightSolveOptions {
  double max_condition = 1e5;   // Above this condition number the solve is regularised.
  bool fail_if_ill_conditioned = false;  // Throw NumericalError (exit 3) instead.
};

struct LightSolve {
  Basis basis = Basis::kPtm;
  Eigen::MatrixXd design;           // N x T: basis weights of each light.
  Eigen::MatrixXd pinv;             // T x N: (regularised) pseudo-inverse of design.
  Eigen::VectorXd singular_values;  // Descending.
  double condition = 0;             // s_max / s_min (inf when rank-deficient).
  double lambda = 0;                // Tikhonov parameter used; 0 when none was needed.
  std::string warning;              // Set when regularised, naming the condition number.
  // Leverage h_ii of each light (diagonal of design * pinv): the leave-one-out residual of a
  // sample is its residual / (1 - h_ii).
  Eigen::VectorXd leverage;
};

// Builds and solves the light matrix. Throws InputError when there are fewer lights than
// the basis has terms, NumericalError when ill-conditioned and fail_if_ill_conditioned.
// When the condition number exceeds max_condition, Tikhonov regularisation with
// lambda = s_max / max_condition keeps the solution finite (filter s / (s^2 + lambda^2)).
LightSolve SolveLights(Basis basis, const std::vector<Eigen::Vector3d>& lights_in_object,
                       const LightSolveOptions& options);

}  // namespace ptm
