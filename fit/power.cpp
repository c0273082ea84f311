#include "fit/power.h"

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ptm {
namespace {
constexpr float kClipped = 0.98f;     // A sample at or above this (of full scale) may be clipped.
constexpr double kDark = 0.02;        // Predictions below this say too little about a ratio.
constexpr double kMinElevationSin = 0.1;  // Light at under 6 degrees over a reference: left out.
constexpr size_t kMinRatios = 20;     // Fewer usable samples than this: the image's power is unknown.
const double kNaN = std::numeric_limits<double>::quiet_NaN();
// Model error no estimate states (a glossy ball's lobe in its diffuse part, a card's sheen):
// 1% of the power, added to every stated uncertainty when estimates are compared or tested.
constexpr double kModelFloor = 0.01;
// The powers that `--power auto` estimated are applied only when they jitter from shot to shot
// by more than their uncertainty explains, at this one-sided chi-square quantile (99%).
constexpr double kSpreadQuantileZ = 2.326;

// The chi-square quantile of `dof` degrees of freedom at the normal quantile z
// (Wilson-Hilferty: good to a percent from 3 degrees up).
double ChiSquareQuantile(int dof, double z) {
  const double k = dof, a = 2 / (9 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

double Median(std::vector<double>* v) {
  const size_t mid = v->size() / 2;
  std::nth_element(v->begin(), v->begin() + mid, v->end());
  return (*v)[mid];
}

// Normalises the known powers to a geometric mean of 1.
void Normalise(std::vector<double>* power) {
  double sum = 0;
  int known = 0;
  for (double p : *power)
    if (std::isfinite(p) && p > 0) sum += std::log(p), ++known;
  if (known == 0) return;
  const double gain = std::exp(-sum / known);
  for (double& p : *power) p *= gain;
}

// Per image: the median of the ratios and its robust relative standard error (1.25 MAD-sigmas
// over the square root of the count), or NaN with a note when there are too few ratios or
// the median is too uncertain to be of use.
PowerEstimate FromRatios(PowerSource source, std::vector<std::vector<double>>* ratios, size_t needed,
                         size_t total, const std::string& what) {
  constexpr double kMaxUncertainty = 0.05;
  PowerEstimate e;
  e.source = source;
  e.power.assign(ratios->size(), kNaN);
  e.uncertainty.assign(ratios->size(), kNaN);
  e.notes.assign(ratios->size(), "");
  for (size_t i = 0; i < ratios->size(); ++i) {
    std::vector<double>& r = (*ratios)[i];
    if (r.size() < std::max(needed, kMinRatios)) {
      e.notes[i] = std::to_string(r.size()) + " usable " + what + " samples of " + std::to_string(total) +
                   " (the rest clip, are unlit or too dark)";
      continue;
    }
    const double median = Median(&r);
    for (double& x : r) x = std::abs(x - median);
    const double se = 1.2533 * 1.4826 * Median(&r) / std::sqrt(static_cast<double>(r.size())) / median;
    if (!(median > 0) || !(se <= kMaxUncertainty)) {
      char note[160];
      std::snprintf(note, sizeof(note), "the %s samples are too noisy to tell (+-%.1f%%)", what.c_str(), se * 100);
      e.notes[i] = note;
      continue;
    }
    e.power[i] = median;
    e.uncertainty[i] = se;
  }
  Normalise(&e.power);
  return e;
}
// The basis at the directions of `images` (all when empty): the design of the smooth part.
Eigen::MatrixXd SmoothDesign(Basis basis, const std::vector<Eigen::Vector3d>& directions,
                             const std::vector<int>& images = {}) {
  const int terms = BasisTerms(basis);
  const size_t rows = images.empty() ? directions.size() : images.size();
  Eigen::MatrixXd a(rows, terms);
  for (size_t j = 0; j < rows; ++j) {
    double w[kMaxTerms];
    EvalBasis(basis, directions[images.empty() ? j : images[j]], w);
    for (int k = 0; k < terms; ++k) a(j, k) = w[k];
  }
  return a;
}
}  // namespace

void RemoveSmoothPart(Basis basis, const std::vector<Eigen::Vector3d>& directions, std::vector<double>* power) {
  const int n = static_cast<int>(directions.size());
  if (n <= BasisTerms(basis)) return;
  const Eigen::MatrixXd smooth = SmoothDesign(basis, directions);
  Eigen::VectorXd logs(n);
  for (int i = 0; i < n; ++i) logs(i) = std::log((*power)[i]);
  const Eigen::VectorXd rough = logs - smooth * smooth.colPivHouseholderQr().solve(logs);
  for (int i = 0; i < n; ++i) (*power)[i] = std::exp(rough(i));
}

PowerEstimate PowersFromObject(const SampleSet& samples, const FitLights& lights, Basis basis,
                               const FitOptions& options) {
  const int n = static_cast<int>(lights.size()), cn = samples.channels, terms = BasisTerms(basis);
  PowerEstimate estimate;
  estimate.source = PowerSource::kObject;
  estimate.power.assign(n, 1.0);
  estimate.uncertainty.assign(n, kNaN);
  estimate.notes.assign(n, "");
  if (n <= terms + 1) {
    for (std::string& note : estimate.notes) note = "too few images to tell powers from the object";
    estimate.power.assign(n, kNaN);
    return estimate;
  }
  const std::vector<SampleGroup> groups = GroupSamples(samples, lights, options.tile_tolerance_deg, 256);
  LightSolveOptions solve_options = options.solve;
  solve_options.fail_if_ill_conditioned = false;
  // I - H of group g: symmetric and idempotent; solved again when needed rather than held (a
  // few ms, where holding them costs 13 kB a group).
  auto residual_maker = [&](size_t g) {
    const LightSolve solve = SolveLights(basis, groups[g].directions, solve_options);
    return Eigen::MatrixXd(Eigen::MatrixXd::Identity(n, n) - solve.design * solve.pinv);
  };
  // q = 1 / power, so that q_i v_i(x) = B_i a(x): linear in q. The part of log q the basis
  // spans is held at 0 (RemoveSmoothPart); the rest, log q = R c with R an orthonormal basis of
  // the complement, minimises sum_x w_x |(I - H) diag(v_x) q|^2. About the current q_k, with
  // u_x = v_x o q_k and q = q_k o (1 + R c), that is (1 + R c)^T S (1 + R c), a quadratic in c,
  // with S = sum over groups of (sum_x w_x u_x u_x^T) o (I - H) (o: element-wise; I - H is a
  // projection, so (I - H)^T (I - H) = I - H).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(SmoothDesign(basis, lights.directions));
  const Eigen::MatrixXd full_q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd complement = full_q.rightCols(n - terms);
  // Each pixel's channels summed (a power scales them alike), divided by the falloff; NaN when
  // some channel of some image is near full scale (it may clip: its value is not the signal).
  std::vector<float> corrected(samples.pixels.size() * n), scratch(static_cast<size_t>(n) * cn);
  for (size_t s = 0; s < samples.pixels.size(); ++s) {
    CorrectedSample(samples, lights, s, false, SampleSpace(), scratch.data());  // Linear light.
    const float* raw = samples.Values(s);
    bool clipped = false;  // (Or unseen: a sample a validity mask left out, NaN.)
    for (int j = 0; j < n * cn; ++j) clipped |= raw[j] >= kClipped || std::isnan(raw[j]);
    for (int i = 0; i < n; ++i) {
      float sum = 0;
      for (int c = 0; c < cn; ++c) sum += scratch[i * cn + c];
      corrected[s * n + i] = clipped ? std::numeric_limits<float>::quiet_NaN() : sum;
    }
  }
  std::vector<float> weight(samples.pixels.size(), 1.0f), residual(samples.pixels.size(), 0.0f);
  Eigen::VectorXd q = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd normal;
  double sigma2 = 0;
  Eigen::VectorXd u(n);
  for (int it = 0; it < std::max(1, options.power.iterations); ++it) {
    Eigen::MatrixXd scatter = Eigen::MatrixXd::Zero(n, n), outer(n, n);
    double weights = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      outer.setZero();
      for (size_t s : groups[g].samples) {
        if (std::isnan(corrected[s * n]) || weight[s] == 0) {
          weight[s] = 0;
          continue;
        }
        for (int i = 0; i < n; ++i) u(i) = corrected[s * n + i] * q(i);
        outer.selfadjointView<Eigen::Lower>().rankUpdate(u, weight[s]);
        weights += weight[s];
      }
      scatter += outer.selfadjointView<Eigen::Lower>().toDenseMatrix().cwiseProduct(residual_maker(g));
    }
    normal = complement.transpose() * scatter * complement;
    const Eigen::VectorXd c = normal.ldlt().solve(-complement.transpose() * scatter * Eigen::VectorXd::Ones(n));
    // Gauss-Newton in the logs: q = q_k (1 + R c) is the linearisation of q_k exp(R c), which
    // keeps log q out of the basis' span, as the ambiguity is multiplicative.
    const Eigen::VectorXd step = complement * c;
    const double change = step.cwiseAbs().maxCoeff();
    q = q.cwiseProduct(step.array().exp().matrix());
    estimate.iterations = it + 1;
    // Reweighting: each sample's residual against the model at these powers, Huber weights at
    // 2 robust deviations (shadows and highlights the basis does not follow weigh less).
    std::vector<double> r;
    double sum2 = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      const Eigen::MatrixXd m = residual_maker(g);
      for (size_t s : groups[g].samples) {
        if (weight[s] == 0) continue;
        for (int i = 0; i < n; ++i) u(i) = corrected[s * n + i] * q(i);
        residual[s] = static_cast<float>((m * u).norm());
        r.push_back(residual[s]);
        sum2 += weight[s] * residual[s] * residual[s];
      }
    }
    sigma2 = weights > 0 ? sum2 / weights / std::max(1, n - terms) : 0;
    if (r.empty()) break;
    const double scale = 2 * 1.4826 * Median(&r);
    for (size_t j = 0; j < weight.size(); ++j)
      if (weight[j] > 0) weight[j] = residual[j] <= scale ? 1.0f : static_cast<float>(scale / residual[j]);
    if (change < 1e-6) break;
  }
  const Eigen::MatrixXd cov = complement * normal.ldlt().solve(Eigen::MatrixXd::Identity(n - terms, n - terms)) *
                              complement.transpose() * sigma2;
  for (int i = 0; i < n; ++i) {
    if (!(q(i) > 0)) {
      estimate.power[i] = kNaN;
      estimate.notes[i] = "no positive power fits the object";
      continue;
    }
    estimate.power[i] = 1 / q(i);
    estimate.uncertainty[i] = std::sqrt(std::max(0.0, cov(i, i)));  // Relative: q = q_k (1 + R c).
  }
  Normalise(&estimate.power);
  return estimate;
}

PowerEstimate PowersFromReference(const SampleSet& region, const FitLights& lights) {
  const int n = static_cast<int>(lights.size()), cn = region.channels;
  const cv::Size size(region.width, region.height);
  // A card that clips anywhere in an image tells nothing of it: its pixels left are the darker
  // ones (less falloff, less light, noise below the mean), and their median reads low.
  constexpr double kMaxClippedFraction = 0.01;
  std::vector<std::vector<double>> ratios(n);
  std::vector<size_t> clipped_pixels(n, 0);
  for (size_t s = 0; s < region.pixels.size(); ++s) {
    const cv::Point p = region.At(s);
    const float* v = region.Values(s);
    for (int i = 0; i < n; ++i) {
      const LampSample lamp = SeeLamp(lights, i, p.x, p.y, size);
      const double falloff = lamp.irradiance / lights.Power(i);
      bool clipped = false;
      double sum = 0;
      for (int c = 0; c < cn; ++c) clipped |= v[i * cn + c] >= kClipped, sum += v[i * cn + c];
      clipped_pixels[i] += clipped;
      if (lamp.direction.z() < kMinElevationSin) continue;
      if (!clipped && sum > 0) ratios[i].push_back(sum / cn / (falloff * lamp.direction.z()));
    }
  }
  PowerEstimate e = FromRatios(PowerSource::kReference, &ratios, (region.pixels.size() + 3) / 4,
                               region.pixels.size(), "reference");
  for (int i = 0; i < n; ++i)
    if (clipped_pixels[i] > kMaxClippedFraction * region.pixels.size() && std::isfinite(e.power[i])) {
      e.power[i] = e.uncertainty[i] = kNaN;
      e.notes[i] = "the reference clips in " + std::to_string(clipped_pixels[i]) + " of its " +
                   std::to_string(region.pixels.size()) + " pixels";
    }
  Normalise(&e.power);
  return e;
}

PowerEstimate PowersFromSpheres(const std::vector<SampleSet>& discs, const std::vector<Eigen::Vector3d>& spheres,
                                const FitLights& lights) {
  const int n = static_cast<int>(lights.size());
  constexpr double kHighlightCos = 0.9659;  // Pixels whose normal is within 15 degrees of the half vector.
  std::vector<std::vector<double>> ratios(n);
  size_t total = 0;
  for (size_t k = 0; k < discs.size(); ++k) {
    const SampleSet& d = discs[k];
    const Eigen::Vector3d& sphere = spheres[k];
    const cv::Size size(d.width, d.height);
    total += d.pixels.size();
    for (size_t s = 0; s < d.pixels.size(); ++s) {
      const cv::Point p = d.At(s);
      const double nx = (p.x - sphere.x()) / sphere.z(), ny = -(p.y - sphere.y()) / sphere.z();
      const double r2 = nx * nx + ny * ny;
      if (r2 >= 1) continue;
      const Eigen::Vector3d normal(nx, ny, std::sqrt(1 - r2));
      const float* v = d.Values(s);
      // The ball's point under the pixel: its centre on the positions' plane, plus r n.
      const Eigen::Vector3d point = PlanePoint(sphere.x(), sphere.y(), size) + sphere.z() * normal;
      for (int i = 0; i < n; ++i) {
        const LampSample lamp = SeeLampFrom(lights, i, point);
        const double nl = normal.dot(lamp.direction);
        if (nl < 0.2 || normal.dot((lamp.direction + Eigen::Vector3d::UnitZ()).normalized()) > kHighlightCos) continue;
        bool clipped = false;
        double sum = 0;
        for (int c = 0; c < d.channels; ++c) clipped |= v[i * d.channels + c] >= kClipped, sum += v[i * d.channels + c];
        if (clipped || std::isnan(sum)) continue;  // (NaN: a validity mask left it out.)
        ratios[i].push_back(sum / d.channels / (lamp.irradiance / lights.Power(i) * nl));
      }
    }
  }
  return FromRatios(PowerSource::kSpheres, &ratios, (total + 7) / 8, total, "sphere");
}

PowerEstimate CombineSmoothRough(Basis basis, const PowerEstimate& smooth, const PowerEstimate& object,
                                 const std::vector<Eigen::Vector3d>& directions) {
  const int n = static_cast<int>(directions.size()), terms = BasisTerms(basis);
  PowerEstimate out = smooth;
  std::vector<double> rough = object.power;  // The object's jitter: its estimate less the smooth part.
  for (double& p : rough) p = std::isfinite(p) ? p : 1;
  RemoveSmoothPart(basis, directions, &rough);
  std::vector<int> known;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(smooth.power[i])) known.push_back(i);
  if (static_cast<int>(known.size()) <= terms) return out;
  // The smooth part: fitted to what `smooth` says less the object's jitter, so that the images
  // it tells need not be all (the jitter is free of the basis' span over all images, not over
  // a subset: fitting `smooth` alone there would take some jitter for smooth). Unweighted: the
  // per-image uncertainties are alike, and a few small ones would take the fit over.
  Eigen::VectorXd b(known.size());
  for (size_t j = 0; j < known.size(); ++j) b(j) = std::log(smooth.power[known[j]] / rough[known[j]]);
  const Eigen::VectorXd fitted = SmoothDesign(basis, directions) *
                                 SmoothDesign(basis, directions, known).colPivHouseholderQr().solve(b);
  for (int i = 0; i < n; ++i) {
    const double log_model = std::log(rough[i]) + fitted(i);
    // Where `smooth` tells the image too, the two are averaged by their uncertainties.
    const double se_o = object.uncertainty.empty() ? kNaN : object.uncertainty[i];
    const double se_s = smooth.uncertainty.empty() ? kNaN : smooth.uncertainty[i];
    double log_power = log_model;
    if (std::isfinite(smooth.power[i]) && std::isfinite(se_o) && std::isfinite(se_s) && se_o > 0 && se_s > 0) {
      const double wo = 1 / (se_o * se_o), ws = 1 / (se_s * se_s);
      log_power = (wo * log_model + ws * std::log(smooth.power[i])) / (wo + ws);
    }
    out.power[i] = std::exp(log_power);
    out.notes[i].clear();
  }
  Normalise(&out.power);
  return out;
}

double JitterDisagreement(Basis basis, const PowerEstimate& estimate, const PowerEstimate& object,
                          const std::vector<Eigen::Vector3d>& directions) {
  const int terms = BasisTerms(basis);
  std::vector<int> known;
  for (size_t i = 0; i < directions.size(); ++i)
    if (std::isfinite(estimate.power[i]) && std::isfinite(object.power[i])) known.push_back(static_cast<int>(i));
  if (static_cast<int>(known.size()) <= terms) return kNaN;
  // The log ratio is the smooth part the object lacks plus both estimates' errors: what the
  // basis cannot fit of it is the disagreement.
  Eigen::VectorXd b(known.size());
  for (size_t j = 0; j < known.size(); ++j) b(j) = std::log(estimate.power[known[j]] / object.power[known[j]]);
  const Eigen::MatrixXd a = SmoothDesign(basis, directions, known);
  const Eigen::VectorXd residual = b - a * a.colPivHouseholderQr().solve(b);
  return std::sqrt(residual.squaredNorm() / std::max<double>(1, static_cast<double>(known.size()) - terms));
}

int FillFrom(const PowerEstimate& fallback, PowerEstimate* estimate) {
  std::vector<double> logs;
  for (size_t i = 0; i < estimate->power.size(); ++i)
    if (std::isfinite(estimate->power[i]) && std::isfinite(fallback.power[i]))
      logs.push_back(std::log(estimate->power[i] / fallback.power[i]));
  const double gain = logs.empty() ? 1.0 : std::exp(Median(&logs));
  int filled = 0;
  for (size_t i = 0; i < estimate->power.size(); ++i)
    if (!std::isfinite(estimate->power[i]) && std::isfinite(fallback.power[i]))
      estimate->power[i] = fallback.power[i] * gain, ++filled;
  Normalise(&estimate->power);
  return filled;
}

double RmsLogDifference(const PowerEstimate& a, const PowerEstimate& b) {
  std::vector<double> d;
  for (size_t i = 0; i < a.power.size() && i < b.power.size(); ++i)
    if (std::isfinite(a.power[i]) && std::isfinite(b.power[i])) d.push_back(std::log(a.power[i] / b.power[i]));
  if (d.empty()) return kNaN;
  double mean = 0, sum = 0;
  for (double x : d) mean += x / d.size();
  for (double x : d) sum += (x - mean) * (x - mean);
  return std::sqrt(sum / d.size());
}

PowerSpread SpreadOf(const PowerEstimate& e, Basis basis, const std::vector<Eigen::Vector3d>& directions) {
  std::vector<int> known;
  for (size_t i = 0; i < e.power.size(); ++i)
    if (std::isfinite(e.power[i]) && e.power[i] > 0 && i < e.uncertainty.size() && std::isfinite(e.uncertainty[i]))
      known.push_back(static_cast<int>(i));
  PowerSpread s;
  const int m = static_cast<int>(known.size()), terms = BasisTerms(basis);
  if (m < terms + 3) return s;
  // Weighted least squares of the logs on the smooth design; the chi-square of what is left.
  Eigen::MatrixXd a = SmoothDesign(basis, directions, known);
  Eigen::VectorXd y(m);
  for (int j = 0; j < m; ++j) {
    const double sigma = std::hypot(e.uncertainty[known[j]], kModelFloor);
    a.row(j) /= sigma, y(j) = std::log(e.power[known[j]]) / sigma;
  }
  const Eigen::VectorXd rough = y - a * a.colPivHouseholderQr().solve(y);
  s.chi2 = rough.squaredNorm();
  s.dof = m - terms;
  s.bound = ChiSquareQuantile(s.dof, kSpreadQuantileZ);
  return s;
}

std::vector<double> EstimatePowers(const std::vector<std::filesystem::path>& paths, const FitOptions& options,
                                   const FitLights& lights, Basis basis, const PowerSamples& first,
                                   FitSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<PowerEstimate> estimates;
  estimates.push_back(PowersFromObject(*first.grid, lights, basis, options));
  if (!first.region.pixels.empty()) estimates.push_back(PowersFromReference(first.region, lights));
  if (!first.discs.empty()) estimates.push_back(PowersFromSpheres(first.discs, options.power.spheres, lights));
  // A reference or the spheres must tell at least half the images: the ones left would be a
  // biased few (a card that clips under the high lights tells only the low ones).
  auto tells_half = [&](PowerSource source) {
    for (const PowerEstimate& e : estimates)
      if (e.source == source)
        return 2 * std::count_if(e.power.begin(), e.power.end(), [](double p) { return std::isfinite(p); }) >=
               static_cast<long>(e.power.size());
    return false;
  };
  PowerSource source = options.power.source;
  if (source != PowerSource::kAuto && source != PowerSource::kObject && !tells_half(source)) {
    summary->warnings.push_back("the " + PowerSourceName(source) +
                                " power estimate tells fewer than half the images (it clips, or is too faint): "
                                "not used; the powers come from the spheres if they tell, else the object");
    source = PowerSource::kAuto;
  }
  if (source == PowerSource::kAuto) source = tells_half(PowerSource::kSpheres) ? PowerSource::kSpheres : PowerSource::kObject;
  PowerEstimate* chosen = nullptr;
  for (PowerEstimate& e : estimates)
    if (e.source == source) chosen = &e;
  // Spheres in the frame do not make a flash: what `auto` estimated is applied only when the
  // powers jitter from shot to shot by more than their uncertainty explains. The part that is
  // smooth in the light direction is left out of the test: the model takes it up, and it is
  // what a model error looks like (a glossy ball's lobe leaks a 2% trend with elevation into
  // its diffuse part, which applied cost a capture at one power 0.9 dB).
  const PowerSpread spread = SpreadOf(*chosen, basis, lights.directions);
  if (options.power.source == PowerSource::kAuto && spread.dof > 0 && spread.chi2 <= spread.bound) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "the %s' power estimate does not jitter from shot to shot beyond its uncertainty (chi-square "
                  "%.1f over %d degrees of freedom, the 99%% bound %.1f): fitted at power 1 (--power %s applies it)",
                  PowerSourceName(chosen->source).c_str(), spread.chi2, spread.dof, spread.bound,
                  PowerSourceName(chosen->source).c_str());
    summary->power_note = text;
    summary->power.clear();
    summary->power_estimates = estimates;
    summary->power_source = PowerSource::kNone;
    summary->seconds_power = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return {};
  }
  for (size_t i = 0; i < chosen->power.size(); ++i)
    if (!std::isfinite(chosen->power[i]))
      summary->warnings.push_back(
          "no " + PowerSourceName(chosen->source) + " power for " + paths[i].filename().string() + " (" +
          chosen->notes[i] + ")" +
          (chosen->source == PowerSource::kObject ? ": fitted at power 1"
                                                  : ": its smooth part from the other images, its jitter from the object"));
  // Checks: two estimates of one thing agree within their uncertainty, or one of them is
  // wrong and a person should look. Against the object, only the jitter can be compared.
  bool object_agrees = true;
  for (PowerEstimate& e : estimates) {
    if (&e == chosen) continue;
    if (e.source == PowerSource::kObject) e.rms_log_difference = JitterDisagreement(basis, *chosen, e, lights.directions);
    else if (chosen->source == PowerSource::kObject) e.rms_log_difference = JitterDisagreement(basis, e, *chosen, lights.directions);
    else e.rms_log_difference = RmsLogDifference(e, *chosen);
    double expected = 0;
    int both = 0;
    for (size_t i = 0; i < e.power.size(); ++i)
      if (std::isfinite(e.uncertainty[i]) && std::isfinite(chosen->uncertainty[i]))
        expected += e.uncertainty[i] * e.uncertainty[i] + chosen->uncertainty[i] * chosen->uncertainty[i], ++both;
    expected = both ? std::sqrt(expected / both) : 0;
    constexpr double kAgreementFloor = kModelFloor;
    if (std::isfinite(e.rms_log_difference) && e.rms_log_difference > kAgreementFloor + 3 * expected) {
      char text[320];
      if (e.source == PowerSource::kObject) {
        object_agrees = false;
        std::snprintf(text, sizeof(text),
                      "the object's power estimate (through the %s basis) disagrees with the %s' by %.1f%% rms "
                      "from shot to shot, where their uncertainty allows %.1f%%: the %s' are used alone (a "
                      "basis that follows the surface better may agree; see the report)",
                      BasisName(basis).c_str(), PowerSourceName(chosen->source).c_str(), e.rms_log_difference * 100,
                      (kAgreementFloor + 3 * expected) * 100, PowerSourceName(chosen->source).c_str());
      } else {
        std::snprintf(text, sizeof(text),
                      "the %s and %s power estimates disagree: %.1f%% rms from shot to shot, where their "
                      "uncertainty allows %.1f%%; look at the report's power estimates",
                      PowerSourceName(e.source).c_str(), PowerSourceName(chosen->source).c_str(),
                      e.rms_log_difference * 100, (kAgreementFloor + 3 * expected) * 100);
      }
      summary->warnings.push_back(text);
    }
  }
  // The object's jitter joins a direct measurement (a card, the spheres) only when the two
  // agree: the object's estimate leans on the model (a basis that cannot follow the surface
  // bends it), the card's and the spheres' do not. Otherwise the measurement alone, the
  // images it cannot tell filled from the object.
  PowerEstimate used = *chosen;
  if (chosen->source != PowerSource::kObject && object_agrees)
    used = CombineSmoothRough(basis, *chosen, estimates[0], lights.directions);
  else if (chosen->source != PowerSource::kObject)
    FillFrom(estimates[0], &used);
  for (double& p : used.power)
    if (!std::isfinite(p)) p = 1;
  chosen = &used;
  summary->power = chosen->power;
  summary->power_source = chosen->source;
  summary->power_estimates = estimates;
  summary->seconds_power = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return chosen->power;
}

}  // namespace ptm
