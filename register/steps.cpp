#include "register/steps.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "register/relit.h"
#include "register/static_surround.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr double kFeatureSigmaPx = 1;    // Expected error of a keypoint match (working pixels).
constexpr double kEccSigmaPx = 0.2;      // Of a pairwise ECC transform (moving shading biases it).
constexpr int kEccGridSide = 3;          // Evidence points per side for an ECC transform.
constexpr int kMinLevelPx = 48;          // Smallest relit pyramid level (longer side).
constexpr double kMinCentreSine = 0.02;  // Angles below ~1 degree say little about the centre.

// "a; b": GCC 12 misreads `(cond ? "" : "; ") + s` as an overlapping memcpy (-Wrestrict).
void Append(std::string* list, const std::string& item) {
  if (!list->empty()) list->append("; ");
  list->append(item);
}

std::vector<cv::Point2d> ToDouble(const std::vector<cv::Point2f>& v) {
  return {v.begin(), v.end()};
}

// Least-squares centre of the rotations in the transforms: t_i = (I - R_i) c. False when the
// angles are too small to tell.
bool CentreFromTransforms(const Work& w, Eigen::Vector2d* center) {
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  double strongest = 0;
  for (size_t i = 0; i < w.images.size(); ++i) {
    if (!w.Active(i) || !w.has_estimate[i] || static_cast<int>(i) == w.reference) continue;
    const cv::Matx33d& m = w.transform[i];
    Eigen::Matrix2d a;
    a << 1 - m(0, 0), -m(0, 1), -m(1, 0), 1 - m(1, 1);
    ata += a.transpose() * a;
    atb += a.transpose() * Eigen::Vector2d(m(0, 2), m(1, 2));
    strongest = std::max(strongest, std::abs(std::sin(RotationDeg(m) * std::numbers::pi / 180)));
  }
  if (strongest < kMinCentreSine || std::abs(ata.determinant()) < 1e-12) return false;
  *center = ata.inverse() * atb;
  return center->allFinite();
}
}  // namespace

std::string Methods::Describe() const {
  std::string s;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!s.empty()) s += ',';
    s += name;
  };
  add(nominal, "nominal"), add(search, "search"), add(features, "features"), add(ecc, "ecc"), add(turntable, "turntable"),
      add(relit, "relit");
  return s;
}

Methods ResolveMethods(const std::string& text, CaptureKind kind) {
  Methods m;
  if (text == "auto") {
    m.features = true;
    if (kind == CaptureKind::kTurntable) m.search = m.turntable = m.relit = true;
    else m.ecc = true;
    return m;
  }
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name == "nominal") m.nominal = true;
    else if (name == "search") m.search = true;
    else if (name == "features") m.features = true;
    else if (name == "ecc") m.ecc = true;
    else if (name == "turntable") m.turntable = true;
    else if (name == "relit") m.relit = true;
    else
      throw UsageError("--method '" + name +
                       "': give auto or a comma list of nominal, search, features, ecc, turntable, relit");
  }
  if (m.Describe().empty()) throw UsageError("--method: nothing to run");
  if ((m.turntable || m.search) && kind != CaptureKind::kTurntable)
    throw UsageError(std::string("--method ") + (m.turntable ? "turntable" : "search") +
                     " needs a turntable capture (kind \"turntable\")");
  return m;
}

int Work::Threads() const {
  return options->threads > 0 ? options->threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void Work::Fail(size_t i, const std::string& reason) {
  images[i].status = RegisterStatus::kFailed;
  images[i].reason = reason;
}

void Work::Fallback(size_t i, const std::string& reason) {
  if (images[i].status == RegisterStatus::kFailed) return;
  images[i].status = RegisterStatus::kFallback;
  Append(&images[i].reason, reason);
}

void Work::Suspect(size_t i, const std::string& reason) {
  if (images[i].status == RegisterStatus::kFailed) return;
  images[i].status = RegisterStatus::kSuspect;
  Append(&images[i].reason, reason);
}

void Work::Note(size_t i, const std::string& note) {
  Append(&images[i].notes, note);
}

void StartNominal(Work& w) {
  const std::vector<CaptureImage>& in = w.capture->images;
  const double reference_deg = in[static_cast<size_t>(w.reference)].turntable_deg.value_or(0);
  for (size_t i = 0; i < in.size(); ++i) {
    if (!in[i].turntable_deg) {
      if (w.methods.nominal)
        throw InputError(in[i].path.filename().string() +
                         ": --method nominal needs turntable_deg for every image");
      continue;
    }
    w.angle_deg[i] = *in[i].turntable_deg - reference_deg;
    w.transform[i] = TurntableReferenceFromImage(w.angle_deg[i], w.center);
    w.has_estimate[i] = true;
    if (w.methods.nominal) w.parts[i].push_back("nominal");
  }
}

// Images the reference match missed, placed through their neighbours' matches (a chain of
// i -> i-1 transforms), forward and then backward.
void ChainFromNeighbours(Work& w, const std::vector<FeatureMatch>& previous) {
  const size_t n = w.images.size();
  for (size_t i = 1; i < n; ++i)
    if (w.Active(i) && !w.has_estimate[i] && previous[i].ok && w.has_estimate[i - 1]) {
      w.transform[i] = w.transform[i - 1] * previous[i].reference_from_image;
      w.has_estimate[i] = true;
      w.parts[i].push_back("features");
    }
  for (size_t i = n - 1; i >= 1; --i)
    if (w.Active(i - 1) && !w.has_estimate[i - 1] && previous[i].ok && w.has_estimate[i]) {
      w.transform[i - 1] = w.transform[i] * previous[i].reference_from_image.inv();
      w.has_estimate[i - 1] = true;
      w.parts[i - 1].push_back("features");
    }
}

cv::Mat FeatureMask(const Work& w) {
  if (w.feature_scale == 1) return w.mask;
  cv::Mat m;
  cv::resize(w.mask, m, w.feature_images[static_cast<size_t>(w.reference)].front().size(), 0, 0,
             cv::INTER_NEAREST);
  return m;
}

void RunFeatures(Work& w) {
  const size_t n = w.images.size();
  FeatureOptions fo = w.options->features;
  fo.reject_static = w.capture->kind == CaptureKind::kTurntable;
  std::vector<FeatureSet> sets(n);
  Progress progress("register: features", static_cast<long>(2 * n), w.options->quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      if (w.Active(static_cast<size_t>(i)))
        sets[static_cast<size_t>(i)] =
            DetectFeatures(w.feature_images[static_cast<size_t>(i)],
                           i == w.reference ? FeatureMask(w) : cv::Mat(), fo);
      // Keypoints back into working pixels (INTER_AREA pixel centres).
      const float f = static_cast<float>(w.feature_scale);
      for (cv::KeyPoint& k : sets[static_cast<size_t>(i)].keypoints)
        k.pt = (k.pt + cv::Point2f(0.5f, 0.5f)) / f - cv::Point2f(0.5f, 0.5f), k.size /= f;
      progress.Advance();
    }
  });
  const size_t ref = static_cast<size_t>(w.reference);
  std::vector<FeatureMatch> previous(n);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) {
      const size_t i = static_cast<size_t>(k);
      if (i != ref && w.Active(i)) {
        w.matches[i] = MatchFeatures(sets[i], sets[ref], fo);
        // The previous image too: more pairs for the turntable model.
        if (i > 0 && i - 1 != ref && w.Active(i - 1)) previous[i] = MatchFeatures(sets[i], sets[i - 1], fo);
      }
      progress.Advance();
    }
  });
  for (size_t i = 0; i < n; ++i) {
    if (i == ref || !w.Active(i)) continue;
    FeatureMatch& m = w.matches[i];
    // A nominal angle (the turntable's own) that the match contradicts: the match is wrong.
    if (m.ok && w.has_estimate[i]) {
      const double gap = std::abs(std::remainder(RotationDeg(m.reference_from_image) - w.angle_deg[i], 360.0));
      if (gap > w.options->max_nominal_gap_deg) {
        m.ok = false;
        m.reason = "features: the match turns " + std::to_string(gap) +
                   " degrees away from the nominal angle (more than --max-nominal-gap)";
      }
    }
    w.images[i].feature_matches = m.matches;
    w.images[i].feature_inliers = m.inliers;
    w.images[i].inliers_image_px = m.image_px;
    w.images[i].inliers_reference_px = m.reference_px;
    if (m.ok) {
      w.transform[i] = m.reference_from_image;
      w.has_estimate[i] = true;
      w.parts[i].push_back("features");
      w.feature_pairs.push_back({static_cast<int>(i), w.reference, ToDouble(m.image_px),
                                 ToDouble(m.reference_px), kFeatureSigmaPx});
    } else {
      w.Note(i, m.reason);
    }
    if (previous[i].ok)
      w.feature_pairs.push_back({static_cast<int>(i), static_cast<int>(i - 1),
                                 ToDouble(previous[i].image_px), ToDouble(previous[i].reference_px),
                                 kFeatureSigmaPx});
  }
  ChainFromNeighbours(w, previous);
}

void RunPairwiseEcc(Work& w) {
  const size_t n = w.images.size(), ref = static_cast<size_t>(w.reference);
  const RegisterOptions& o = *w.options;
  const cv::Mat moving = Represent(w.grey[ref], o.representation);
  EccOptions eo = o.ecc;
  eo.motion = o.motion;
  const double jump_px = o.max_ecc_jump_px * w.scale;
  Progress progress("register: ecc", static_cast<long>(n), o.quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k) {
      const size_t i = static_cast<size_t>(k);
      if (i != ref && w.Active(i)) {
        w.ecc[i] = RunEcc(Represent(w.grey[i], o.representation), moving, w.mask, w.transform[i], eo);
        const double moved =
            CornerDisplacement(w.ecc[i].reference_from_image, w.transform[i], w.grey[i].size()).max_px;
        if (w.ecc[i].converged && moved > jump_px) {
          w.ecc[i].converged = false;
          w.ecc[i].reason = "ECC moved the corners " + std::to_string(moved / w.scale) +
                            " px from its start (more than --max-ecc-jump)";
        }
      }
      progress.Advance();
    }
  });
  for (size_t i = 0; i < n; ++i) {
    if (i == ref || !w.Active(i)) continue;
    const EccResult& e = w.ecc[i];
    if (e.converged) {
      w.transform[i] = e.reference_from_image;
      w.has_estimate[i] = true;
      w.images[i].score = e.score;
      w.parts[i].push_back("ecc");
    } else if (w.has_estimate[i]) {
      w.Fallback(i, e.reason + "; kept the " +
                        (w.parts[i].empty() ? std::string("nominal start") : w.parts[i].back()));
    } else {
      w.Fail(i, e.reason);
    }
  }
}

void RunTurntable(Work& w) {
  const size_t n = w.images.size();
  std::vector<PairEvidence> pairs = w.feature_pairs;
  for (size_t i = 0; i < n; ++i) {
    if (!w.Active(i) || !w.ecc[i].converged) continue;
    PairEvidence e{static_cast<int>(i), w.reference, {}, {}, kEccSigmaPx};
    const cv::Size s = w.grey[i].size();
    for (int a = 0; a < kEccGridSide; ++a)
      for (int b = 0; b < kEccGridSide; ++b) {
        const cv::Point2d p((s.width - 1) * (a + 0.5) / kEccGridSide,
                            (s.height - 1) * (b + 0.5) / kEccGridSide);
        e.pa.push_back(p), e.pb.push_back(Apply(w.ecc[i].reference_from_image, p));
      }
    pairs.push_back(std::move(e));
  }
  for (size_t i = 0; i < n; ++i)
    if (w.has_estimate[i]) w.angle_deg[i] = RotationDeg(w.transform[i]);
  Eigen::Vector2d center = w.center;
  if (!w.options->center_px && !w.center_known) CentreFromTransforms(w, &center);
  TurntableSolveOptions so = w.options->turntable;
  so.threads = w.Threads();
  const TurntableFit fit = FitTurntable(w.reference, center, w.angle_deg, pairs, {}, so);
  w.center = fit.center_px;
  w.center_known = fit.usable;
  w.turntable_report = fit.report;
  for (size_t i = 0; i < n; ++i) {
    if (!w.Active(i)) continue;
    if (!fit.constrained[i] && !w.has_estimate[i] && static_cast<int>(i) != w.reference) {
      w.Fail(i, "no evidence for the turntable model (" +
                    (w.images[i].notes.empty() ? std::string("no method placed it") : w.images[i].notes) + ")");
      continue;
    }
    w.angle_deg[i] = fit.angles_deg[i];
    w.transform[i] = TurntableReferenceFromImage(fit.angles_deg[i], w.center);
    w.images[i].residual_px = fit.rms_px[i] / w.scale;
    w.has_estimate[i] = true;
    if (static_cast<int>(i) != w.reference) w.parts[i].push_back("turntable");
  }
}

void RunRelit(Work& w) {
  const RegisterOptions& o = *w.options;
  const size_t n = w.images.size();
  std::vector<RelitImage> images(n);
  for (size_t i = 0; i < n; ++i) {
    const CaptureImage& c = w.capture->images[i];
    const bool turntable = w.capture->kind == CaptureKind::kTurntable;
    std::optional<Eigen::Vector3d> light =
        turntable ? c.light_in_camera : (c.light_in_object ? c.light_in_object : c.light_in_camera);
    if (!light)
      throw InputError(c.path.filename().string() +
                       ": --method relit needs a light per image (run `ptm lights` first)");
    images[i].grey = w.grey[i];
    images[i].light = *light;
    images[i].active = w.Active(i) && (w.has_estimate[i] || static_cast<int>(i) == w.reference);
    images[i].reference_from_image = w.transform[i];
    images[i].angle_deg = w.angle_deg[i];
  }
  RelitOptions ro;
  if (!ParseRelitBasis(o.relit_basis, &ro.basis)) throw UsageError("bad --relit-basis");
  const RelitBasis asked_basis = ro.basis;
  ro.iterations = o.relit_iterations;
  ro.outlier_sigmas = o.outlier_sigmas;
  ro.gauss_newton = o.relit_align == "gn";
  ro.align_steps = o.relit_steps;
  ro.ecc = o.ecc;
  ro.ecc.motion = o.motion;
  ro.turntable = w.methods.turntable;
  ro.turn_lights = w.capture->kind == CaptureKind::kTurntable;
  ro.solve = o.turntable;
  ro.solve.threads = w.Threads();
  ro.quiet = o.quiet;
  // Coarse to fine: the whole refinement on each pyramid level, the answer starting the next.
  // No level smaller than kMinLevelPx on its longer side (too little left to align).
  int levels = 1;
  const int longer = std::max(w.grey.front().cols, w.grey.front().rows);
  while (levels < o.relit_levels && (longer >> levels) >= kMinLevelPx) ++levels;
  RelitSummary s;
  Eigen::Vector2d center = w.center;
  std::vector<cv::Mat> greys = w.grey;
  std::vector<std::vector<cv::Mat>> pyramid(static_cast<size_t>(levels));
  cv::Mat mask = w.mask;
  const cv::Mat asked =
      w.mask.clone();  // masks[0] is w.mask itself, and loses the static region below.
  std::vector<cv::Mat> masks{mask};
  pyramid[0] = greys;
  for (int l = 1; l < levels; ++l) {
    for (cv::Mat& g : greys) cv::pyrDown(g, g);
    pyramid[static_cast<size_t>(l)] = greys;
    cv::Mat m;
    cv::resize(masks.back(), m, greys.front().size(), 0, 0, cv::INTER_NEAREST);
    masks.push_back(m);
  }
  // A background that does not turn would hold every image still: find it once, on the
  // coarsest level, and leave it out at every level (unless the user gave a mask or a disc).
  if (ro.turn_lights && o.mask.empty() && !o.disc) {
    const int top = levels - 1;
    const double f = 1.0 / (1 << top);
    std::vector<RelitImage> coarse = images;
    for (size_t i = 0; i < n; ++i) {
      coarse[i].grey = pyramid[static_cast<size_t>(top)][i];
      coarse[i].reference_from_image = PyramidTransform(images[i].reference_from_image, f);
    }
    cv::Mat still = StaticRegion(coarse, masks[static_cast<size_t>(top)], ro);
    w.static_fraction = cv::countNonZero(still) / static_cast<double>(still.total());
    for (int l = top; l >= 0; --l) {
      cv::Mat at_level;
      cv::resize(still, at_level, masks[static_cast<size_t>(l)].size(), 0, 0, cv::INTER_NEAREST);
      masks[static_cast<size_t>(l)] &= ~at_level;
    }
  }
  for (int l = levels - 1; l >= 0; --l) {
    const double f = 1.0 / (1 << l);
    // The coarsest level converges the slow, collective part of the motion cheaply; each finer
    // level, four times dearer, gets half the iterations of the one above; the finest its own.
    ro.iterations = l == 0 && levels > 1
                        ? o.relit_fine_iterations
                        : std::max(1, o.relit_iterations >> (levels - 1 - l));
    for (size_t i = 0; i < n; ++i) {
      images[i].grey = pyramid[static_cast<size_t>(l)][i];
      images[i].reference_from_image = PyramidTransform(images[i].reference_from_image, f);
    }
    ro.tolerance_px = o.relit_tolerance_px * w.scale * f;
    // The PTM biquadratic drifts on the blurred coarse levels when iterated (measured on
    // samples/turntable.json: 1.6 px after the coarse iterations, 0.08 px on the finest level
    // alone): the coarse levels use the linear basis, the finest the one asked for.
    ro.basis = asked_basis == RelitBasis::kQuadratic && l > 0 ? RelitBasis::kLinear : asked_basis;
    const cv::Mat& level_mask = masks[static_cast<size_t>(l)];
    s = RefineRelit(images, w.reference, level_mask, center * f, ro, &w.predictions);
    // On the coarsest level, the relit model chooses between the angle search's candidates
    // where an image matches clearly worse than the others; then the level again.
    if (l == levels - 1 && w.methods.search &&
        ChooseCandidates(w, images, level_mask, s.center_px, ro, w.predictions) > 0)
      s = RefineRelit(images, w.reference, level_mask, s.center_px, ro, &w.predictions);
    center = s.center_px / f;
    for (RelitImage& im : images) im.reference_from_image = PyramidTransform(im.reference_from_image, 1 / f);
  }
  s.center_px = center;
  w.center = s.center_px;
  // The static surround again for the validity masks, at the working scale and the final
  // transforms, wherever most images see it.
  if (ro.turn_lights && o.mask.empty() && !o.disc) {
    const auto start = std::chrono::steady_clock::now();
    w.still = StaticRegionSeen(images, asked, ro);
    w.seconds_still =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  for (size_t i = 0; i < n; ++i) {
    if (!images[i].active) continue;
    w.transform[i] = images[i].reference_from_image;
    w.angle_deg[i] = images[i].angle_deg;
    w.images[i].iterations = images[i].iterations;
    w.images[i].score = images[i].score;
    if (w.methods.turntable) w.images[i].residual_px = images[i].residual_px / w.scale;
    if (!images[i].converged) w.Fallback(i, "relit " + images[i].reason);
    else if (static_cast<int>(i) != w.reference) w.parts[i].push_back("relit");
  }
  w.images[static_cast<size_t>(w.reference)].iterations = s.iterations;
  w.images[static_cast<size_t>(w.reference)].method = "reference";
  w.relit_iterations = s.iterations;
  w.relit_last_update_px = s.last_update_px / w.scale;
  w.turntable_report = s.report;
  std::vector<double> last_move(n, 0);
  for (size_t i = 0; i < n; ++i) last_move[i] = images[i].last_move_px;
  SelfCheck(w, last_move);
}

}  // namespace ptm::reg
