// Learned model kinds (issue 22): each pixel holds K coefficients of a PCA of the capture's
// responses over its lights (RGB concatenated, code values), and the mean and eigen-responses
// are interpolated over light direction, pulled back to dmax outside the lights' hull:
//   rbf       a Gaussian RBF of the angle between lights with an HSH-4 trend (a joint saddle
//             system);
//   bilinear  a G x G grid over the light's equidistant projection (lu, lv), bilinear between
//             the 4 nodes around the light, the nodes fitted by least squares with a thin-plate
//             smoothness penalty (model/learned_grid.cpp).
// Either is linear in the samples at the training lights: interp = FitMap() [mu | E] per channel,
// and a light's value is Features(l)^T interp. For one light every pixel shares the per-channel
// weights w_c (K + 1 each): I_c = w_c0 + sum_k w_ck c_k. docs/formats.md "Learned kinds" gives
// the stored tables.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ptm {

inline constexpr int kMaxLearnedPlanes = 64;
// Floats of the weights any model kind's light needs (EvalLightWeights): the basis' terms, or
// 3 x (K + 1) for a learned kind.
inline constexpr int kMaxLightWeights = 3 * (kMaxLearnedPlanes + 1);
inline constexpr double kLearnedHullLimitRad =
    0.2;                                      // Lights pulled back to this far outside the hull.
inline constexpr int kLearnedTrendTerms = 4;  // HSH-4 trend.
inline constexpr int kMaxLearnedGrid = 32;    // bilinear: at most 32 x 32 nodes.

// "rbf" or "bilinear".
bool IsLearnedKind(const std::string& name);

struct LearnedTables {
  std::string kind = "rbf";         // "rbf" | "bilinear".
  int planes = 0;                   // K.
  // rbf: the Gaussian's width (rad) and the kernel matrix's ridge. bilinear: sigma unused (0),
  // ridge the smoothness weight lambda the nodes were fitted with (not needed to evaluate).
  double sigma = 0.3, ridge = 0.1;
  int grid = 0;  // bilinear: G, nodes per side of the (lu, lv) grid; 0 for rbf.
  double hull_limit_rad = kLearnedHullLimitRad;
  std::vector<Eigen::Vector3d> lights;  // The N training lights (unit, object frame).
  // interp[(c * F + j) * (K + 1) + k]: Lambda_c, the interpolation coefficients of the mean
  // (k = 0) and eigen-response k - 1 of channel c at feature j (F = Features(): N + 4 for rbf,
  // G^2 for bilinear, node j = row * G + column).
  std::vector<float> interp;
  std::vector<float> mean;           // 3N: the mean response, channel-major.
  std::vector<float> basis;          // 3N x K, row-major: the eigen-responses (for conversion).
  std::vector<float> luminance_ptm;  // 6 x (K + 1): [1; c] to the luminance PTM (derived modes).
  std::vector<Eigen::Vector2d>
      hull;  // Convex polygon of the lights' equidistant projections (derived).

  int Lights() const { return static_cast<int>(lights.size()); }
  int Weights() const { return 3 * (planes + 1); }
  int Features() const;  // F: N + 4 (rbf) or G^2 (bilinear).
  // phi(l), F values, of a light already hull-limited.
  Eigen::VectorXd Features(const Eigen::Vector3d& l) const;
  // The F x N map from samples at the training lights to the interpolation coefficients
  // (SaddleSolve or GridSolve with sigma, ridge, grid).
  Eigen::MatrixXd FitMap() const;
  // Recomputes `hull` from the lights; call after setting them.
  void Prepare();
  // Throws InputError naming `source` when the tables' sizes or values are inconsistent.
  void Validate(const std::string& source) const;
  // The per-channel weights of one light, w[c * (K + 1) + k], in code values / full scale.
  void LightWeights(const Eigen::Vector3d& light, float* w) const;
  // The luminance PTM of a pixel's coefficients (6 terms, PTM basis order).
  void LuminancePtm(const float* coeffs, float* ptm6) const;
};

// A learned kind's interpolator as the files name it (ptmkit.learned.kernel and .trend, the
// compact form's "kernel" and "trend").
inline const char* LearnedKernel(const std::string& kind) {
  return kind == "bilinear" ? "bilinear-equidistant" : "gaussian-angle";
}
inline const char* LearnedTrend(const std::string& kind) { return kind == "bilinear" ? "none" : "hsh4"; }

// The interpolator's building blocks, shared by the fit's cross-validation.
double AngleKernel(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double sigma);
// The (N + 4) x N map from samples at the lights to the interpolant's coefficients: the
// block of [[G + ridge I, H], [H^T, 0]]^-1 that multiplies [v; 0].
Eigen::MatrixXd SaddleSolve(const std::vector<Eigen::Vector3d>& lights, double sigma, double ridge);
// phi(l) = [g(l, l_1..l_N), h_0..h_3(l)] of a light (already hull-limited).
Eigen::VectorXd LightFeatures(const std::vector<Eigen::Vector3d>& lights, const Eigen::Vector3d& l,
                              double sigma);
// A light's azimuthal-equidistant projection: theta_z (x, y) / |(x, y)|, radians from the pole.
Eigen::Vector2d Equidistant(const Eigen::Vector3d& l);
// bilinear (model/learned_grid.cpp). A light's grid coordinates (lu, lv) in [-1, 1]^2: its
// azimuthal-equidistant projection theta_z (x, y) / |(x, y)| over pi / 2, clamped to the square.
Eigen::Vector2d GridCoordinates(const Eigen::Vector3d& l);
// The G^2 bilinear weights of a light (4 non-zero, summing to 1).
Eigen::VectorXd GridFeatures(int grid, const Eigen::Vector3d& l);
// The G^2 x N map from samples at the lights to the node values: (B^T B + lambda' R)^-1 B^T,
// B the lights' bilinear weights, R the grid's thin-plate energy (squared second differences),
// lambda' = lambda trace(B^T B) / trace(R) so lambda does not depend on G or N.
Eigen::MatrixXd GridSolve(const std::vector<Eigen::Vector3d>& lights, int grid, double lambda);

// Convex polygon (counter-clockwise) of the lights' azimuthal-equidistant projections; empty
// when degenerate (fewer than 3 lights or no area).
std::vector<Eigen::Vector2d> EquidistantHull(const std::vector<Eigen::Vector3d>& lights);
// How far (rad, in the equidistant projection) `light` lies outside the hull; 0 inside it or
// when the hull is empty.
double HullDistance(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector3d& light);
// `light` pulled back along the line to its nearest hull point to `dmax` outside the hull, when
// it lies farther out; else unchanged.
Eigen::Vector3d HullLimit(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector3d& light,
                          double dmax);

}  // namespace ptm
