#include "model/light_solve.h"

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <sstream>

#include "capture/base/error.h"

namespace ptm {

LightSolve SolveLights(Basis basis, const std::vector<Eigen::Vector3d>& lights,
                       const LightSolveOptions& options) {
  const int n = static_cast<int>(lights.size());
  const int terms = BasisTerms(basis);
  if (n < terms)
    throw InputError(std::to_string(n) + " lights are fewer than the " + std::to_string(terms) +
                     " terms of the " + BasisName(basis) + " basis: use a smaller basis or more images");
  LightSolve solve;
  solve.basis = basis;
  solve.design.resize(n, terms);
  for (int i = 0; i < n; ++i) {
    double w[kMaxTerms];
    EvalBasis(basis, lights[i], w);
    for (int k = 0; k < terms; ++k) solve.design(i, k) = w[k];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(solve.design, Eigen::ComputeThinU | Eigen::ComputeThinV);
  solve.singular_values = svd.singularValues();
  const double s_max = solve.singular_values(0);
  const double s_min = solve.singular_values(terms - 1);
  solve.condition = s_min > 0 ? s_max / s_min : std::numeric_limits<double>::infinity();
  if (!(s_max > 0)) throw NumericalError("the light matrix is zero");
  if (!(solve.condition <= options.max_condition)) {
    std::ostringstream msg;
    msg << "light matrix for the " << BasisName(basis) << " basis is ill-conditioned (condition number "
        << solve.condition << " > " << options.max_condition
        << "; lights on one ring or arc do not constrain every term)";
    if (options.fail_if_ill_conditioned) throw NumericalError(msg.str());
    solve.lambda = s_max / options.max_condition;
    msg << ": regularised with lambda " << solve.lambda;
    solve.warning = msg.str();
  }
  Eigen::VectorXd filter(terms);
  for (int k = 0; k < terms; ++k) {
    const double s = solve.singular_values(k);
    filter(k) = s / (s * s + solve.lambda * solve.lambda);
  }
  solve.pinv = svd.matrixV() * filter.asDiagonal() * svd.matrixU().transpose();
  solve.leverage = (solve.design * solve.pinv).diagonal();
  return solve;
}

}  // namespace ptm
