#include "fit/learned_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/row_reader.h"
#include "fit/gather_samples.h"
#include "model/fit_sink.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
// The interpolators' candidates (docs/accuracy.md, "Learned kinds"); the cross-validation picks
// one pair for each kind. rbf: widths of the Gaussian of the angle (rad) and ridges on its unit
// diagonal. bilinear: nodes per side of the grid and the thin-plate smoothness weight.
constexpr double kSigmas[] = {0.15, 0.2, 0.25, 0.3, 0.4, 0.5};
constexpr double kRidges[] = {0.01, 0.03, 0.1, 0.3, 1.0};
constexpr int kGrids[] = {8, 12, 16, 20, 24};
constexpr double kSmoothness[] = {1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0};
constexpr int kMaxFolds = 8;

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Indices (into `points`) of the vertices of the convex hull of points[idx], collinear ones left
// out; all of idx when the points have no area.
std::vector<int> HullVertices(const std::vector<Eigen::Vector2d>& points, std::vector<int> idx) {
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return points[a].x() < points[b].x() ||
           (points[a].x() == points[b].x() && points[a].y() < points[b].y());
  });
  std::vector<int> hull(2 * idx.size());
  size_t k = 0;
  for (size_t i = 0; i < idx.size(); ++i) {
    while (k >= 2 && Cross(points[hull[k - 2]], points[hull[k - 1]], points[idx[i]]) <= 0) --k;
    hull[k++] = idx[i];
  }
  for (size_t i = idx.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(points[hull[k - 2]], points[hull[k - 1]], points[idx[i - 1]]) <= 0) --k;
    hull[k++] = idx[i - 1];
  }
  hull.resize(k > 0 ? k - 1 : 0);
  return hull.size() < 3 ? idx : hull;
}

std::vector<Eigen::Vector3d> Pick(const std::vector<Eigen::Vector3d>& all,
                                  const std::vector<int>& idx) {
  std::vector<Eigen::Vector3d> out;
  for (int i : idx) out.push_back(all[i]);
  return out;
}
}  // namespace

std::vector<int> StratifiedFolds(const std::vector<Eigen::Vector3d>& lights, int folds,
                                 int partition) {
  const int n = static_cast<int>(lights.size());
  std::vector<Eigen::Vector2d> xy;
  for (const Eigen::Vector3d& l : lights) xy.emplace_back(l.x(), l.y());
  std::vector<int> layer(n, -1), rest(n);
  std::iota(rest.begin(), rest.end(), 0);
  for (int k = 0; !rest.empty(); ++k) {
    const std::vector<int> v = rest.size() < 4 ? rest : HullVertices(xy, rest);
    for (int i : v) layer[i] = k;
    std::vector<int> left;
    for (int i : rest)
      if (layer[i] < 0) left.push_back(i);
    rest = left;
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (layer[a] != layer[b]) return layer[a] < layer[b];
    return std::atan2(xy[a].y(), xy[a].x()) < std::atan2(xy[b].y(), xy[b].x());
  });
  std::vector<int> fold(n);
  // Block b (the b-th run of `folds` lights in that order) is dealt rotated by b * partition:
  // every partition keeps one light of each block in each fold, and no two group alike.
  for (int r = 0; r < n; ++r) fold[order[r]] = (r + (r / folds) * partition) % folds;
  return fold;
}

Eigen::MatrixXf LearnedFoldWeights(const LearnedTables& params,
                                   const std::vector<Eigen::Vector3d>& train,
                                   const std::vector<Eigen::Vector3d>& test) {
  LearnedTables t;
  t.kind = params.kind, t.sigma = params.sigma, t.ridge = params.ridge, t.grid = params.grid;
  t.lights = train;
  t.Prepare();
  const Eigen::MatrixXd a = t.FitMap();
  Eigen::MatrixXf w(test.size(), train.size());
  for (size_t j = 0; j < test.size(); ++j)
    w.row(j) = (t.Features(HullLimit(t.hull, test[j], t.hull_limit_rad)).transpose() * a)
                   .cast<float>();
  return w;
}

namespace {
// The complete samples as a lights x (samples * 3) matrix.
Eigen::MatrixXf SampleMatrix(const SampleSet& samples) {
  std::vector<size_t> complete;
  for (size_t s = 0; s < samples.pixels.size(); ++s)
    if (samples.Complete(s)) complete.push_back(s);
  const int n = samples.lights, cn = samples.channels;
  Eigen::MatrixXf y(n, complete.size() * cn);
  for (size_t j = 0; j < complete.size(); ++j) {
    const float* v = samples.Values(complete[j]);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < cn; ++c) y(i, j * cn + c) = v[i * cn + c];
  }
  return y;
}

// Fold k of `folds`: its held-out lights, the rest, and the rest's rows of y.
struct FoldSplit {
  std::vector<int> train, test;
  Eigen::MatrixXf ytrain;
};
FoldSplit SplitFold(const Eigen::MatrixXf& y, const std::vector<int>& folds, int k) {
  FoldSplit split;
  for (int i = 0; i < static_cast<int>(folds.size()); ++i) (folds[i] == k ? split.test : split.train).push_back(i);
  split.ytrain.resize(static_cast<Eigen::Index>(split.train.size()), y.cols());
  for (size_t i = 0; i < split.train.size(); ++i) split.ytrain.row(i) = y.row(split.train[i]);
  return split;
}

// PSNR of a predicted row of every sample against the held-out one.
double RowPsnr(const Eigen::MatrixXf& predicted, Eigen::Index row, const Eigen::MatrixXf& y, int light) {
  const double mse = (predicted.row(row) - y.row(light)).squaredNorm() / std::max<Eigen::Index>(1, y.cols());
  return 10 * std::log10(1 / std::max(mse, 1e-12));
}

// Per-light held-out PSNR of each weight function, fold by fold.
std::vector<std::vector<double>> FoldedPsnrs(const Eigen::MatrixXf& y,
                                             const std::vector<Eigen::Vector3d>& lights,
                                             const std::vector<int>& folds,
                                             const std::vector<FoldWeights>& fns) {
  const int n = static_cast<int>(lights.size()),
            f = *std::max_element(folds.begin(), folds.end()) + 1;
  std::vector<std::vector<double>> psnr(fns.size(), std::vector<double>(n, 0));
  for (int k = 0; k < f; ++k) {
    const FoldSplit split = SplitFold(y, folds, k);
    if (split.test.empty()) continue;
    const std::vector<Eigen::Vector3d> ltrain = Pick(lights, split.train), ltest = Pick(lights, split.test);
    cv::parallel_for_(cv::Range(0, static_cast<int>(fns.size())), [&](const cv::Range& range) {
      for (int g = range.start; g < range.end; ++g) {
        const Eigen::MatrixXf pred = (fns[g](ltrain, ltest) * split.ytrain).cwiseMax(0.0f).cwiseMin(1.0f);
        for (size_t j = 0; j < split.test.size(); ++j)
          psnr[g][split.test[j]] = RowPsnr(pred, static_cast<Eigen::Index>(j), y, split.test[j]);
      }
    });
  }
  return psnr;
}

double Mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / std::max<size_t>(1, v.size());
}
}  // namespace

double FoldedPsnr(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                  const std::vector<int>& folds, const FoldWeights& weights) {
  return Mean(FoldedPsnrs(SampleMatrix(samples), lights, folds, {weights})[0]);
}

namespace {
// Per-light held-out PSNR of the basis' per-channel fit on `y` (SampleMatrix), fold by fold.
std::vector<double> PolynomialPsnrs(const Eigen::MatrixXf& y,
                                    const std::vector<Eigen::Vector3d>& lights,
                                    const std::vector<int>& folds, Basis basis,
                                    int censor_iterations) {
  const int t = BasisTerms(basis), n = static_cast<int>(lights.size());
  auto matrix = [t, basis](const std::vector<Eigen::Vector3d>& l) {
    Eigen::MatrixXf b(l.size(), t);
    for (size_t i = 0; i < l.size(); ++i) {
      double w[kMaxTerms];
      EvalBasis(basis, l[i], w);
      for (int k = 0; k < t; ++k) b(i, k) = static_cast<float>(w[k]);
    }
    return b;
  };
  const int f = *std::max_element(folds.begin(), folds.end()) + 1;
  std::vector<double> psnr(n, 0);
  for (int k = 0; k < f; ++k) {
    const FoldSplit split = SplitFold(y, folds, k);
    const std::vector<int>& test = split.test;
    const Eigen::MatrixXf& ytrain = split.ytrain;
    if (test.empty()) continue;
    const Eigen::MatrixXf b = matrix(Pick(lights, split.train));
    const Eigen::MatrixXf pinv =
        b.cast<double>().completeOrthogonalDecomposition().pseudoInverse().cast<float>();
    Eigen::MatrixXf a = pinv * ytrain;
    // As the fit censors: a sample at full scale says "at least", so where the fit predicts
    // more it takes the prediction (EM, the fit's iterations; fit/accumulate.h). Only the
    // columns with such a sample change, so only they are iterated.
    std::vector<Eigen::Index> clipped;
    for (Eigen::Index j = 0; censor_iterations > 0 && j < ytrain.cols(); ++j)
      if ((ytrain.col(j).array() >= 1.0f).any()) clipped.push_back(j);
    if (!clipped.empty()) {
      Eigen::MatrixXf yc(ytrain.rows(), static_cast<Eigen::Index>(clipped.size()));
      Eigen::MatrixXf ac(a.rows(), yc.cols());
      for (size_t k = 0; k < clipped.size(); ++k)
        yc.col(k) = ytrain.col(clipped[k]), ac.col(k) = a.col(clipped[k]);
      for (int it = 0; it < censor_iterations; ++it) {
        const Eigen::MatrixXf predicted = b * ac;
        ac = pinv * (yc.array() >= 1.0f).select(yc.cwiseMax(predicted), yc).matrix();
      }
      for (size_t k = 0; k < clipped.size(); ++k) a.col(clipped[k]) = ac.col(k);
    }
    const Eigen::MatrixXf pred = (matrix(Pick(lights, test)) * a).cwiseMax(0.0f).cwiseMin(1.0f);
    for (size_t j = 0; j < test.size(); ++j) {
      psnr[test[j]] = RowPsnr(pred, static_cast<Eigen::Index>(j), y, test[j]);
    }
  }
  return psnr;
}
}  // namespace

double PolynomialFoldedPsnr(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                            const std::vector<int>& folds, Basis basis, int censor_iterations,
                            std::vector<double>* per_light) {
  const std::vector<double> psnr =
      PolynomialPsnrs(SampleMatrix(samples), lights, folds, basis, censor_iterations);
  if (per_light) *per_light = psnr;
  return Mean(psnr);
}

bool ChooseLearned(const FitOptions& options, const FitLights& lights, const SampleSet& samples,
                   int channels, bool censor, FitSummary* summary, LearnedFit* chosen) {
  std::string why;
  if (!LearnedEligible(lights, options, channels, &why)) return false;
  const int n = static_cast<int>(lights.size()), nf = std::min(kMaxFolds, n);
  // The partitions of the lights into folds (the first is every kind's; the race adds the
  // rest) and the complete samples, made once for every kind.
  const int parts = std::min(kPartitions, nf);
  std::vector<std::vector<int>> partition;
  for (int p = 0; p < parts; ++p) partition.push_back(StratifiedFolds(lights.directions, nf, p));
  const std::vector<int>& folds = partition[0];
  const Eigen::MatrixXf y = SampleMatrix(samples);
  // Every kind scored on the first partition of the lights into folds (the learned kinds with
  // their own cross-validated interpolators; the polynomials censored as the fit censors).
  struct Candidate {
    KindScore score;
    std::vector<double> per_light;
    LearnedFit learned;  // Its tables for a learned kind.
    Basis basis = Basis::kPtm;
  };
  std::vector<Candidate> all;
  for (const char* kind : kLearnedKinds) {
    const auto start = std::chrono::steady_clock::now();
    Candidate c;
    c.learned = FitLearnedTables(samples, lights.directions, options.planes, kind);
    c.per_light = c.learned.cv_per_light;
    c.score = {kind, c.learned.cv_psnr, c.learned.tables->planes, SecondsSince(start), 1};
    all.push_back(std::move(c));
  }
  const int censor_iterations = censor ? options.censor_iterations : 0;
  for (Basis b : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16}) {
    if (n - (n + kMaxFolds - 1) / kMaxFolds < BasisTerms(b) + options.min_extra_lights) continue;
    const auto start = std::chrono::steady_clock::now();
    Candidate c;
    c.basis = b;
    c.per_light = PolynomialPsnrs(y, lights.directions, folds, b, censor_iterations);
    c.score = {BasisName(b), Mean(c.per_light), 3 * BasisTerms(b), SecondsSince(start), 1};
    all.push_back(std::move(c));
  }
  // Every kind within kRaceMarginDb of the best there, scored again on the other partitions
  // and ranked by its mean over all of them: one partition's luck does not decide a near tie.
  double best0 = -1e300;
  for (const Candidate& c : all) best0 = std::max(best0, c.score.folded_psnr_db);
  for (Candidate& c : all) {
    if (c.score.folded_psnr_db < best0 - kRaceMarginDb) continue;
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::vector<double>> more(parts);
    const bool learned = IsLearnedKind(c.score.kind);
    cv::parallel_for_(cv::Range(1, parts), [&](const cv::Range& range) {
      for (int p = range.start; p < range.end; ++p) {
        if (learned) {
          const LearnedTables& pair = *c.learned.tables;
          more[p] = FoldedPsnrs(y, lights.directions, partition[p],
                                {[&pair](const auto& tr, const auto& te) {
                                  return LearnedFoldWeights(pair, tr, te);
                                }})[0];
        } else {
          more[p] = PolynomialPsnrs(y, lights.directions, partition[p], c.basis, censor_iterations);
        }
      }
    });
    for (int p = 1; p < parts; ++p)
      for (int i = 0; i < n; ++i) c.per_light[i] += more[p][i];
    for (double& v : c.per_light) v /= parts;
    c.score.folded_psnr_db = Mean(c.per_light);
    c.score.seconds += SecondsSince(start);
    c.score.partitions = parts;
  }
  // The learned candidate: the best learned kind (ties to the first, rbf); chosen when it
  // beats every polynomial.
  const Candidate* learned = nullptr;
  bool best = true;
  for (const Candidate& c : all) {
    summary->kind_scores.push_back(c.score);
    if (IsLearnedKind(c.score.kind)) {
      if (!learned || c.score.folded_psnr_db > learned->score.folded_psnr_db) learned = &c;
    }
  }
  for (const Candidate& c : all)
    if (!IsLearnedKind(c.score.kind)) best &= learned->score.folded_psnr_db > c.score.folded_psnr_db;
  // Per fold of the first partition, the mean over its lights of each kind: how often the
  // learned kind wins.
  const int f = *std::max_element(folds.begin(), folds.end()) + 1;
  auto fold_means = [&](const std::vector<double>& per_light) {
    std::vector<double> sum(f, 0), count(f, 0);
    for (int i = 0; i < n && i < static_cast<int>(per_light.size()); ++i)
      sum[folds[i]] += per_light[i], ++count[folds[i]];
    for (int k = 0; k < f; ++k) sum[k] = count[k] ? sum[k] / count[k] : -1e300;
    return sum;
  };
  const std::vector<double> learned_means = fold_means(learned->per_light);
  std::vector<double> best_polynomial(f, -1e300);
  for (const Candidate& c : all) {
    if (IsLearnedKind(c.score.kind)) continue;
    const std::vector<double> means = fold_means(c.per_light);
    for (int k = 0; k < f; ++k) best_polynomial[k] = std::max(best_polynomial[k], means[k]);
  }
  summary->learned_folds = 0;
  summary->learned_folds_won = 0;
  for (int k = 0; k < f; ++k)
    if (learned_means[k] > -1e300)
      ++summary->learned_folds, summary->learned_folds_won += learned_means[k] > best_polynomial[k];
  *chosen = learned->learned;
  chosen->cv_psnr = learned->score.folded_psnr_db, chosen->cv_per_light = learned->per_light;
  return best;
}

LearnedFit FitLearnedTables(const SampleSet& samples, const std::vector<Eigen::Vector3d>& lights,
                            int planes, const std::string& kind) {
  const int n = static_cast<int>(lights.size());
  if (!IsLearnedKind(kind)) throw UsageError("unknown learned kind '" + kind + "'");
  if (n < kMinLearnedLights)
    throw InputError(std::to_string(n) + " lights are too few for a learned model (at least " +
                     std::to_string(kMinLearnedLights) + ")");
  if (samples.channels != 3)
    throw InputError("a learned model needs colour photographs (3 channels)");
  const Eigen::MatrixXf y = SampleMatrix(samples);
  const Eigen::Index ns = y.cols() / 3;
  if (ns < 16)
    throw InputError("too few sampled pixels for a learned model (" + std::to_string(ns) + ")");
  // The interpolator's pair by the stratified folds: rbf's (sigma, ridge), bilinear's (grid,
  // smoothness); ties go to the first candidate (the smaller sigma or grid, then ridge).
  const std::vector<int> folds = StratifiedFolds(lights, std::min(kMaxFolds, n));
  std::vector<LearnedTables> candidates;
  if (kind == "bilinear") {
    for (int g : kGrids)
      for (double r : kSmoothness) {
        LearnedTables t;
        t.kind = kind, t.sigma = 0, t.ridge = r, t.grid = g;
        candidates.push_back(t);
      }
  } else {
    for (double s : kSigmas)
      for (double r : kRidges) {
        LearnedTables t;
        t.kind = kind, t.sigma = s, t.ridge = r;
        candidates.push_back(t);
      }
  }
  std::vector<FoldWeights> fns;
  for (const LearnedTables& c : candidates)
    fns.push_back([&c](const auto& train, const auto& test) {
      return LearnedFoldWeights(c, train, test);
    });
  const std::vector<std::vector<double>> psnr = FoldedPsnrs(y, lights, folds, fns);
  LearnedFit fit;
  auto tables = std::make_shared<LearnedTables>();
  fit.cv_psnr = -1e300;
  for (size_t g = 0; g < candidates.size(); ++g) {
    if (Mean(psnr[g]) > fit.cv_psnr)
      fit.cv_psnr = Mean(psnr[g]), fit.cv_per_light = psnr[g], *tables = candidates[g];
  }
  // The PCA of the responses y_p = [R(l_1..l_N), G(..), B(..)], in double.
  Eigen::MatrixXd ys(ns, 3 * n);
  for (Eigen::Index p = 0; p < ns; ++p)
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < n; ++i) ys(p, c * n + i) = y(i, p * 3 + c);
  const Eigen::VectorXd mu = ys.colwise().mean().transpose();
  ys.rowwise() -= mu.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ys.transpose() * ys /
                                                           static_cast<double>(ns));
  const Eigen::VectorXd values = eig.eigenvalues().reverse();
  int rank = 0;
  while (rank < values.size() && values[rank] > 1e-12 * std::max(values[0], 1e-300)) ++rank;
  const int k = std::max(1, std::min({planes, 3 * n, rank, kMaxLearnedPlanes}));
  Eigen::MatrixXd e = eig.eigenvectors().rowwise().reverse().leftCols(k);
  for (int j = 0; j < k; ++j) {
    Eigen::Index at;
    e.col(j).cwiseAbs().maxCoeff(&at);
    if (e(at, j) < 0) e.col(j) *= -1;
  }
  fit.eigen_values.assign(values.data(), values.data() + k);
  fit.explained = values.head(k).sum() / std::max(values.sum(), 1e-300);
  // Lambda_c = A [mu_c | E_c]; the luminance PTM map pinv(B_ptm) [mean_c mu_c | mean_c E_c].
  tables->planes = k;
  tables->lights = lights;
  const Eigen::MatrixXd a = tables->FitMap();
  const int f = tables->Features();
  tables->interp.resize(static_cast<size_t>(3) * f * (k + 1));
  Eigen::MatrixXd lum = Eigen::MatrixXd::Zero(n, k + 1);
  for (int c = 0; c < 3; ++c) {
    Eigen::MatrixXd v(n, k + 1);
    v.col(0) = mu.segment(c * n, n);
    v.rightCols(k) = e.middleRows(c * n, n);
    lum += v / 3.0;
    const Eigen::MatrixXd lam = a * v;
    for (int j = 0; j < f; ++j)
      for (int q = 0; q <= k; ++q)
        tables->interp[(static_cast<size_t>(c) * f + j) * (k + 1) + q] =
            static_cast<float>(lam(j, q));
  }
  Eigen::MatrixXd bptm(n, 6);
  for (int i = 0; i < n; ++i) {
    double w[kMaxTerms];
    EvalBasis(Basis::kPtm, lights[i], w);
    for (int t = 0; t < 6; ++t) bptm(i, t) = w[t];
  }
  const Eigen::MatrixXd lptm = bptm.completeOrthogonalDecomposition().pseudoInverse() * lum;
  for (int t = 0; t < 6; ++t)
    for (int q = 0; q <= k; ++q) tables->luminance_ptm.push_back(static_cast<float>(lptm(t, q)));
  for (int i = 0; i < 3 * n; ++i) tables->mean.push_back(static_cast<float>(mu[i]));
  for (int i = 0; i < 3 * n; ++i)
    for (int q = 0; q < k; ++q) tables->basis.push_back(static_cast<float>(e(i, q)));
  tables->Prepare();
  fit.tables = tables;
  return fit;
}

}  // namespace ptm
