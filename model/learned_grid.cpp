// The bilinear learned kind's interpolator (model/learned.h): a G x G grid of nodes over the
// light's equidistant projection, a light's value the bilinear blend of the 4 nodes around it,
// and the nodes fitted to the N training lights by least squares with a thin-plate smoothness
// penalty, which fills nodes with no light near them smoothly from their neighbours.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "model/learned.h"

namespace ptm {

Eigen::Vector2d GridCoordinates(const Eigen::Vector3d& l) {
  return (Equidistant(l) / (M_PI / 2)).cwiseMax(-1.0).cwiseMin(1.0);
}

Eigen::VectorXd GridFeatures(int grid, const Eigen::Vector3d& l) {
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(grid) * grid);
  const Eigen::Vector2d p = (GridCoordinates(l).array() + 1.0) * (0.5 * (grid - 1));
  const int i = std::clamp(static_cast<int>(std::floor(p.x())), 0, grid - 2),
            j = std::clamp(static_cast<int>(std::floor(p.y())), 0, grid - 2);
  const double fu = std::clamp(p.x() - i, 0.0, 1.0), fv = std::clamp(p.y() - j, 0.0, 1.0);
  phi[j * grid + i] = (1 - fu) * (1 - fv);
  phi[j * grid + i + 1] = fu * (1 - fv);
  phi[(j + 1) * grid + i] = (1 - fu) * fv;
  phi[(j + 1) * grid + i + 1] = fu * fv;
  return phi;
}

Eigen::MatrixXd GridSolve(const std::vector<Eigen::Vector3d>& lights, int grid, double lambda) {
  const int n = static_cast<int>(lights.size()), g2 = grid * grid;
  Eigen::MatrixXd b(n, g2);
  for (int i = 0; i < n; ++i) b.row(i) = GridFeatures(grid, lights[i]).transpose();
  // The thin-plate energy: squared second differences along each axis and twice the squared
  // mixed difference, as sum_s (d_s^T g)^2 over the stencils d_s; its null space is the affine
  // functions, which a grid of lights not all on one line pins down.
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(g2, g2);
  auto add = [&](std::initializer_list<std::pair<int, double>> stencil, double weight) {
    for (const auto& [a, wa] : stencil)
      for (const auto& [c, wc] : stencil) r(a, c) += weight * wa * wc;
  };
  auto at = [grid](int col, int row) { return row * grid + col; };
  for (int row = 0; row < grid; ++row)
    for (int col = 0; col < grid; ++col) {
      if (col + 2 < grid) add({{at(col, row), 1}, {at(col + 1, row), -2}, {at(col + 2, row), 1}}, 1);
      if (row + 2 < grid) add({{at(col, row), 1}, {at(col, row + 1), -2}, {at(col, row + 2), 1}}, 1);
      if (col + 1 < grid && row + 1 < grid)
        add({{at(col, row), 1}, {at(col + 1, row), -1}, {at(col, row + 1), -1}, {at(col + 1, row + 1), 1}},
            2);
    }
  Eigen::MatrixXd m = b.transpose() * b;
  const double scale = m.trace() / std::max(r.trace(), 1e-300);
  m += lambda * scale * r;
  // A whisker of ridge keeps the system definite when the lights lie on one line.
  m.diagonal().array() += 1e-9 * m.trace() / g2;
  return m.ldlt().solve(b.transpose());
}

}  // namespace ptm
