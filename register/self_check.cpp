// Choosing between the angle search's candidates and checking every answer (steps.h).
//
// Each image's final match with its relit prediction (LitCorrelation: every lit pixel, outliers
// included) is compared with the rest of the capture: an image is wrong when it matches clearly
// worse than the others do, whatever the reason (a period of the texture away, a quarter turn on
// a symmetric object, a static background holding it). How well an image can match depends on
// its light: at grazing light the model's shading is far worse (measured: 10 to 18 times the
// median mismatch at 15 degrees of elevation on a correctly registered 2048x2048 capture), and
// above all on the light's elevation (shadows and grazing shading; the nearest lights by
// direction in a spiral are a turn away, up to 10 times better matched). So each image's
// mismatch 1 - correlation is divided by the median of the images lit at the elevations closest
// to its own, which share its shading error but not its misregistration, and that ratio is
// compared with the capture's on a log scale, by its median and MAD.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "register/relit.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr double kMadToSigma = 1.4826;
// Never suspect below three times its neighbours' mismatch: correctly registered images reach
// 2.1 (2048x2048, 40 images), one turned a period or more away 10 and more; misregistrations
// of a pixel or two are what the model residual and the last move catch (bench, docs).
constexpr double kMinMismatchRatio = 3;
constexpr double kRetryRatio = 1.5;        // Candidates are retried above this ratio to the neighbours ...
constexpr double kUncertainMargin = 0.05;  // ... or when the search could hardly tell.
constexpr double kSwitchRatio = 0.8;       // A candidate must match this much better to win.
constexpr double kSameAngleDeg = 2;        // Candidates closer to the current angle: the same.
constexpr double kMaxLastMovePx = 0.25;    // Still moving this much (full px) at the end.
constexpr double kMismatchFloor = 1e-4;    // Log of a perfect match stays finite.
constexpr size_t kNeighbours = 4;          // Images lit at the closest elevations, its judges.

struct Spread {
  double median = 0, sigma = 0;  // Of log mismatch.
};

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

Spread RobustSpread(std::vector<double> logs) {
  Spread s;
  if (logs.empty()) return s;
  s.median = Median(logs);
  for (double& v : logs) v = std::abs(v - s.median);
  s.sigma = kMadToSigma * Median(logs);
  return s;
}

double Mismatch(double correlation) { return std::max(kMismatchFloor, 1 - correlation); }


// Per image (mismatch > 0), its mismatch over the median mismatch of the kNeighbours images lit
// at the closest elevations; 0 where there is none.
std::vector<double> NeighbourRatios(const std::vector<double>& mismatch,
                                    const std::vector<Eigen::Vector3d>& lights) {
  const size_t n = mismatch.size();
  std::vector<double> ratio(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (mismatch[i] <= 0) continue;
    std::vector<std::pair<double, size_t>> by_light;
    for (size_t j = 0; j < n; ++j)
      if (j != i && mismatch[j] > 0)
        by_light.emplace_back(std::abs(std::asin(std::clamp(lights[i].normalized().z(), -1.0, 1.0)) -
                                       std::asin(std::clamp(lights[j].normalized().z(), -1.0, 1.0))),
                              j);
    if (by_light.empty()) continue;
    std::sort(by_light.begin(), by_light.end());
    std::vector<double> near;
    for (size_t k = 0; k < by_light.size() && k < kNeighbours; ++k) near.push_back(mismatch[by_light[k].second]);
    ratio[i] = mismatch[i] / Median(near);
  }
  return ratio;
}

std::vector<double> Logs(const std::vector<double>& v) {
  std::vector<double> logs;
  for (double x : v)
    if (x > 0) logs.push_back(std::log(x));
  return logs;
}
}  // namespace

int ChooseCandidates(Work& w, std::vector<RelitImage>& images, const cv::Mat& mask,
                     const Eigen::Vector2d& center_px, const RelitOptions& o,
                     const std::vector<cv::Mat>& predictions) {
  const size_t n = images.size();
  std::vector<double> mismatch(n, 0);
  std::vector<Eigen::Vector3d> lights(n, Eigen::Vector3d::UnitZ());
  for (size_t i = 0; i < n; ++i) {
    if (!images[i].active || predictions[i].empty()) continue;
    mismatch[i] = Mismatch(LitCorrelation(images[i].grey, images[i].reference_from_image, predictions[i], mask));
    lights[i] = o.turn_lights ? RotateAboutZ(images[i].light, -images[i].angle_deg) : images[i].light;
  }
  const std::vector<double> ratio = NeighbourRatios(mismatch, lights);
  int switched = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!images[i].active || static_cast<int>(i) == w.reference || i >= w.candidates_deg.size()) continue;
    const bool doubtful = ratio[i] > kRetryRatio || w.images[i].search_margin < kUncertainMargin;
    if (!doubtful) continue;
    std::vector<double> others;
    for (double a : w.candidates_deg[i])
      if (std::abs(std::remainder(a - images[i].angle_deg, 360.0)) > kSameAngleDeg) others.push_back(a);
    if (others.empty()) continue;
    const std::vector<AngleTrial> trials = TryAngles(images, i, others, mask, center_px, o);
    const AngleTrial* best = nullptr;
    for (const AngleTrial& t : trials)
      if (t.correlation > -1 && (!best || t.correlation > best->correlation)) best = &t;
    if (!best || Mismatch(best->correlation) > kSwitchRatio * mismatch[i]) continue;
    char note[160];
    std::snprintf(note, sizeof(note),
                  "relit model chose the angle search's %.1f deg over %.1f deg (mismatch %.3f "
                  "against %.3f)",
                  best->angle_deg, images[i].angle_deg, Mismatch(best->correlation), mismatch[i]);
    w.Note(i, note);
    images[i].angle_deg = best->angle_deg;
    images[i].reference_from_image = TurntableReferenceFromImage(best->angle_deg, center_px);
    ++switched;
  }
  return switched;
}

void SelfCheck(Work& w, const std::vector<double>& last_move_px) {
  const RegisterOptions& o = *w.options;
  const size_t n = w.images.size();
  const std::vector<CaptureImage>& in = w.capture->images;
  const size_t ref = static_cast<size_t>(w.reference);
  std::vector<double> mismatch(n, 0);
  std::vector<Eigen::Vector3d> lights(n, Eigen::Vector3d::UnitZ());
  for (size_t i = 0; i < n; ++i) {
    if (!w.Active(i) || i >= w.predictions.size() || w.predictions[i].empty()) continue;
    mismatch[i] = Mismatch(LitCorrelation(w.grey[i], w.transform[i], w.predictions[i], w.mask));
    w.images[i].mismatch = mismatch[i];
    const std::optional<Eigen::Vector3d>& l = in[i].light_in_camera ? in[i].light_in_camera : in[i].light_in_object;
    if (l) lights[i] = w.capture->kind == CaptureKind::kTurntable ? RotateAboutZ(*l, -w.angle_deg[i]) : *l;
  }
  const std::vector<double> ratio = NeighbourRatios(mismatch, lights);
  const Spread spread = RobustSpread(Logs(ratio));
  const std::optional<double> nominal_ref = in[ref].turntable_deg;
  char text[240];
  for (size_t i = 0; i < n; ++i) {
    if (!w.Active(i)) continue;
    w.images[i].mismatch_ratio = ratio[i];
    if (ratio[i] > kMinMismatchRatio && spread.sigma > 0) {
      const double z = (std::log(ratio[i]) - spread.median) / spread.sigma;
      if (z > o.outlier_residuals) {
        std::snprintf(text, sizeof(text),
                      "matches its relit prediction worse than the images lit like it (mismatch "
                      "%.4f, %.1f times theirs, %.1f robust sigmas above the capture's ratio; "
                      "--outlier-residuals %.1f)",
                      mismatch[i], ratio[i], z, o.outlier_residuals);
        w.Suspect(i, text);
      }
    }
    if (i == ref) continue;
    if (w.methods.turntable && w.images[i].residual_px > o.max_model_residual_px) {
      std::snprintf(text, sizeof(text),
                    "its own alignment is %.2f px from the turntable model's (--max-model-residual %.2f)",
                    w.images[i].residual_px, o.max_model_residual_px);
      w.Suspect(i, text);
    }
    if (i < last_move_px.size() && last_move_px[i] / w.scale > kMaxLastMovePx) {
      std::snprintf(text, sizeof(text),
                    "still moving %.2f px at the last relit iteration (not converged)",
                    last_move_px[i] / w.scale);
      w.Suspect(i, text);
    }
    if (in[i].turntable_deg && nominal_ref) {
      const double nominal = *in[i].turntable_deg - *nominal_ref;
      const double gap = std::abs(std::remainder(w.angle_deg[i] - nominal, 360.0));
      if (gap > o.max_nominal_gap_deg) {
        std::snprintf(text, sizeof(text),
                      "ended at %.2f deg, %.2f deg from its nominal %.2f deg (--max-nominal-gap %.1f)",
                      w.angle_deg[i], gap, nominal, o.max_nominal_gap_deg);
        w.Suspect(i, text);
      }
    }
  }
}

}  // namespace ptm::reg
