// FindLights: the spheres, their outlines, the highlights, the closed form and the refinement.
#include "lights/lights.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "lights/checks.h"
#include "lights/detect.h"
#include "lights/highlight.h"
#include "lights/image_stack.h"
#include "lights/outline.h"
#include "lights/passes.h"
#include "lights/refine.h"
#include "lights/saturation.h"
#include "lights/sphere_model.h"
#include "lights/triangulate.h"
#include "lights/work.h"

namespace ptm {
namespace lights {
namespace {

constexpr double kPoorOutlineRmsPx = 0.3;

std::string FormatPx(double px) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f px", px);
  return buffer;
}

// The rim model's reach from a start: a hint's trust region (the rim within (1 + sqrt 2) t of
// it) and a pixel; a detected circle, refitted at the detection scale, is good to a few of
// its pixels.
double RimReach(const SphereWork& s, double detect_scale) {
  if (s.from_hint) return kRimReachPerTrust * s.trust_px + 1;
  return std::max({4.0, 3 / detect_scale, 0.05 * s.start.z()});
}

// Why the rim model's circle does not confirm a hint (empty when it does).
std::string Unconfirmed(const RimModelFit& rim) {
  char why[200];
  if (rim.edges.size() < 12 || !rim.converged) {
    std::snprintf(why, sizeof(why), "the rim shows on %d of its %d bins, too few to fit",
                  static_cast<int>(rim.edges.size()), rim.bins_inside);
  } else if (rim.edges.size() < kMinRimShare * rim.bins_inside) {
    std::snprintf(why, sizeof(why), "the rim shows on only %.0f%% of its outline (at least %.0f%%)",
                  100.0 * rim.edges.size() / rim.bins_inside, 100 * kMinRimShare);
  } else if (rim.rms_px > kPoorOutlineRmsPx) {
    // A sphere's rim fits a circle to a few hundredths of a pixel; edges that scatter this
    // much are not one rim (a dark, blurred JPEG chrome ball's reflections: 0.58 px) and
    // cannot confirm a hint, nor contradict it.
    std::snprintf(why, sizeof(why), "the edges found fit a circle poorly (rms %.2f px)",
                  rim.rms_px);
  } else {
    return {};
  }
  return why;
}

// A hinted sphere: the rim confirms the hint (inside its trust region, held at the edge when it
// wants to leave) or cannot, and then the hint stands as the person gave it.
void SettleHint(SphereWork& s, size_t k, LightsSummary* summary) {
  const std::string why = Unconfirmed(s.rim);
  if (!why.empty()) {
    s.hint_stands = true;
    s.outline = OutlineFit{};
    s.outline.geom = s.start;
    s.outline.composite = "hint";
    s.circle_note = "the hint's: " + why + ", so it cannot confirm the hint";
    summary->warnings.push_back("sphere " + std::to_string(k) + " (hint " + Describe(s.start) +
                                "): " + why +
                                "; the hint's circle is used as given, its "
                                "tolerance (" +
                                FormatPx(s.trust_px) + ") in each light's uncertainty");
    return;
  }
  const Eigen::Vector3d wanted = s.outline.geom;
  const double refused = ClampToTrust(s.start, s.trust_px, &s.outline.geom);
  char note[160];
  std::snprintf(note, sizeof(note),
                "the rim's, %.2f px from the hint (its trust region %.1f px): the rim confirms it",
                (wanted - s.start).cwiseAbs().maxCoeff(), s.trust_px);
  s.circle_note = note;
  if (refused > 0) {
    s.at_trust_edge = true;
    s.refused_px = refused;
    std::snprintf(note, sizeof(note),
                  "the rim's, held at the edge of the hint's trust region (it lies %.1f px "
                  "beyond it)",
                  refused);
    s.circle_note = note;
    summary->warnings.push_back("sphere " + std::to_string(k) + " (hint " + Describe(s.start) +
                                "): its outline wanted " + Describe(wanted) + ", " +
                                FormatPx(refused) + " beyond the hint's trust region of " +
                                FormatPx(s.trust_px) + "; held at the region's edge");
  }
}

// Detection's circles whose rim fits a circle worse than a sphere's rim can (CheckSphere flags
// them) are left out when another sphere's rim is sound: something round in the scene (a ring
// in a tablet's relief: rms 0.61 px beside two balls at 0.04), not a ball. When no rim is sound
// they stay, flagged, so that a person sees why.
void LeaveOutPoorRims(std::vector<SphereWork>* spheres, LightsSummary* summary) {
  const auto poor = [](const SphereWork& s) {
    return !s.from_hint && s.outline.rms_px > MaxOutlineRmsPx(s.outline.geom.z());
  };
  if (std::all_of(spheres->begin(), spheres->end(), poor)) return;
  for (const SphereWork& s : *spheres)
    if (poor(s))
      summary->warnings.push_back("sphere near " + Describe(s.outline.geom) +
                                  ": its rim fits a circle poorly (rms " +
                                  FormatPx(s.outline.rms_px) + "), not a sphere's; left out");
  std::erase_if(*spheres, poor);
}

// The outline of every sphere: the blurred-disc rim model over all images (rim_model.h).
// A detected sphere whose rim is not found gets its start's radius 0 and why in lost[k].
void FitOutlines(std::vector<SphereWork>* spheres, const CameraModel& camera,
                 const Photometry& photometry, double detect_scale, const LightsOptions& o,
                 LightsSummary* summary, std::vector<std::string>* lost) {
  const auto t0 = std::chrono::steady_clock::now();
  lost->assign(spheres->size(), "");
  for (size_t k = 0; k < spheres->size(); ++k) {
    SphereWork& s = (*spheres)[k];
    s.median = MedianImage(s.greys);
    s.maximum = MaxImage(s.greys);
    if (s.greys.size() == 1) {
      // One image: its median is itself and would cancel the highlight. A grey opening wider
      // than any highlight stands in for the background instead.
      const int r = std::max(3, static_cast<int>(s.start.z() / 5));
      cv::morphologyEx(
          s.greys[0], s.median, cv::MORPH_OPEN,
          cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    }
    RimModelOptions ro;
    ro.reach_px = RimReach(s, detect_scale);
    ro.blur_px = o.rim_blur_px;
    ro.noise_floor = photometry.quantum / std::sqrt(12.0);
    std::vector<const cv::Mat*> images;
    for (const cv::Mat& g : s.greys) images.push_back(&g);
    s.rim = FitRimModel(images, s.crop.tl(), camera, s.start, ro);
    s.outline.geom = s.rim.geom;
    s.outline.edges = s.rim.edges;
    s.outline.rms_px = s.rim.rms_px;
    s.outline.contrast = s.rim.contrast;
    s.outline.rays_inside = s.rim.bins_inside;
    s.outline.composite = "images";
    if (s.from_hint) {
      SettleHint(s, k, summary);
    } else if (s.rim.edges.size() < 12) {
      // Detection's circle, but no rim where the images were read: not a sphere to use.
      (*lost)[k] = "sphere near " + Describe(s.start) + ": its rim shows on only " +
                   std::to_string(s.rim.edges.size()) +
                   " bins of its outline (is it there, and does its rim stand out?)";
      s.start.z() = 0;
      continue;
    } else {
      s.start = s.outline.geom;
      s.circle_note = "the rim's (no hint)";
    }
    // A sphere's rim fits a circle to a few hundredths of a pixel; far worse means something
    // else (the rim unlit against a dark background, a wrong hint) and lights that are off.
    if (!s.hint_stands && s.outline.rms_px > kPoorOutlineRmsPx)
      summary->warnings.push_back(
          "sphere " + Describe(s.outline.geom) + ": its outline fits poorly (rms " +
          std::to_string(s.outline.rms_px) + " px over " + std::to_string(s.outline.edges.size()) +
          " points); check overlays/");
  }
  summary->seconds_outline += SecondsSince(t0);
}

// The outlines, and for each detected sphere whose rim is not found detection's next circle
// that overlapped it, read and fitted in turn; then the spheres without a rim are left out
// (InputError when none is left) and so are poor rims.
void OutlinePass(const std::vector<std::filesystem::path>& paths, cv::Size size,
                 const LinearDecoder& decoder, ValidMasks& masks, const CameraModel& camera,
                 const Photometry& photometry, double detect_scale, const LightsOptions& o,
                 std::vector<SphereWork>* spheres, LightsSummary* summary) {
  std::vector<std::string> lost;
  FitOutlines(spheres, camera, photometry, detect_scale, o, summary, &lost);
  for (;;) {
    std::vector<size_t> retry;
    std::vector<SphereWork> again;
    for (size_t k = 0; k < spheres->size(); ++k) {
      const SphereWork& s = (*spheres)[k];
      if (s.start.z() != 0 || s.alternates.empty()) continue;
      retry.push_back(k);
      SphereWork& w = again.emplace_back(StartAt(s.alternates.front().geom, false, o));
      w.confidence = s.alternates.front().score;
      w.alternates.assign(s.alternates.begin() + 1, s.alternates.end());
      summary->warnings.push_back(lost[k] + "; detection's next circle that overlaps it, " +
                                  Describe(w.start) + ", tried instead");
    }
    if (retry.empty()) break;
    CropPass(paths, size, decoder, masks, o, &again, nullptr, summary);  // The level stays.
    std::vector<std::string> why;
    FitOutlines(&again, camera, photometry, detect_scale, o, summary, &why);
    for (size_t j = 0; j < retry.size(); ++j)
      (*spheres)[retry[j]] = std::move(again[j]), lost[retry[j]] = why[j];
  }
  std::vector<std::string> left_out;
  for (size_t k = 0; k < spheres->size(); ++k)
    if ((*spheres)[k].start.z() == 0) left_out.push_back(lost[k]);
  std::erase_if(*spheres, [](const SphereWork& s) { return s.start.z() == 0; });
  if (spheres->empty()) throw InputError(left_out.front());
  for (const std::string& why : left_out) summary->warnings.push_back(why + "; left out");
  LeaveOutPoorRims(spheres, summary);
}

// Closed-form highlights on every sphere in every image, then each image's status against the
// typical peak of its sphere.
void FindHighlights(std::vector<SphereWork>* spheres, const LightsOptions& o, double saturation,
                    LightsSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  HighlightOptions ho;
  ho.min_contrast = o.min_highlight_contrast;
  ho.max_area = o.max_highlight_area;
  ho.ambiguous_ratio = o.ambiguous_ratio;
  ho.saturation = saturation;
  for (SphereWork& s : *spheres) {
    s.obs.resize(s.greys.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(s.greys.size())), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i)
        s.obs[static_cast<size_t>(i)] = FindHighlight(s.greys[static_cast<size_t>(i)], s.median,
                                                      s.crop.tl(), s.outline.geom, ho);
    });
    std::vector<double> peaks;
    int shaded = 0, found = 0;  // shaded: found once the shading was taken away.
    for (const HighlightObservation& h : s.obs) {
      if (h.found && !h.ambiguous) peaks.push_back(h.best.peak);
      shaded += h.found && h.shading_removed, found += h.found;
    }
    s.diffuse = 2 * shaded >= std::max(1, found);
    std::nth_element(peaks.begin(), peaks.begin() + static_cast<long>(peaks.size() / 2),
                     peaks.end());
    s.typical_peak = peaks.empty() ? 0 : peaks[peaks.size() / 2];
  }
  const double seconds = SecondsSince(t0);
  summary->seconds_highlights = seconds;
  summary->seconds_per_image_ms +=
      1000 * seconds / static_cast<double>(spheres->front().greys.size());
}

// A person's highlight (the manifest's highlight_px) replaces what was found, on the sphere whose
// disc holds it; it is not refined.
void ApplyHandHighlights(const Capture& capture, std::vector<SphereWork>* spheres) {
  for (SphereWork& s : *spheres) s.by_hand.assign(capture.images.size(), false);
  for (size_t i = 0; i < capture.images.size(); ++i) {
    const std::optional<Eigen::Vector2d>& p = capture.images[i].highlight_px;
    if (!p) continue;
    bool placed = false;
    for (SphereWork& s : *spheres) {
      if ((*p - s.outline.geom.head<2>()).norm() >= s.outline.geom.z()) continue;
      HighlightObservation& h = s.obs[i];
      h.found = true;
      h.ambiguous = false;
      h.best = Blob{};
      h.best.centroid_px = *p;
      h.best.peak = s.typical_peak;  // Not shadowed: a person saw it.
      h.best.radius_px = 1;
      s.by_hand[i] = true;
      placed = true;
      break;
    }
    if (!placed) {
      char where[96];
      std::snprintf(where, sizeof(where), "highlight_px (%.1f, %.1f)", p->x(), p->y());
      throw InputError(capture.images[i].path.filename().string() + ": " + where +
                       " lies on none of the spheres");
    }
  }
}

LightStatus StatusOf(const HighlightObservation& h, double typical_peak, const LightsOptions& o) {
  if (!h.found) return LightStatus::kNoHighlight;
  if (h.ambiguous) return LightStatus::kAmbiguous;
  if (h.best.peak < o.shadowed_ratio * typical_peak) return LightStatus::kShadowed;
  return LightStatus::kOk;
}

}  // namespace
}  // namespace lights

std::string ToString(LightStatus status) {
  switch (status) {
    case LightStatus::kOk:
      return "ok";
    case LightStatus::kShadowed:
      return "shadowed";
    case LightStatus::kNoHighlight:
      return "no-highlight";
    case LightStatus::kAmbiguous:
      return "ambiguous";
    case LightStatus::kSuspect:
      return "suspect";
  }
  return "?";
}

bool ParseLightStatus(const std::string& text, LightStatus* status) {
  for (LightStatus s : {LightStatus::kOk, LightStatus::kShadowed, LightStatus::kNoHighlight,
                        LightStatus::kAmbiguous, LightStatus::kSuspect})
    if (ToString(s) == text) return *status = s, true;
  return false;
}

void LightsOptions::Check() const {
  auto fail = [](const std::string& m) { throw UsageError("lights: " + m); };
  if (max_spheres < 1) fail("--max-spheres must be at least 1");
  if (!(min_radius_px >= 3)) fail("--min-radius must be at least 3 pixels");
  if (max_radius_px != 0 && !(max_radius_px > min_radius_px))
    fail("--max-radius must exceed --min-radius");
  if (detect_images < 1) fail("--detect-images must be at least 1");
  if (!(min_highlight_contrast > 0 && min_highlight_contrast < 1))
    fail("--min-contrast must be in (0, 1)");
  if (!(max_highlight_area > 0 && max_highlight_area <= 1))
    fail("--max-highlight-area must be in (0, 1]");
  if (!(ambiguous_ratio > 0 && ambiguous_ratio <= 1)) fail("--ambiguous-ratio must be in (0, 1]");
  if (!(shadowed_ratio >= 0 && shadowed_ratio < 1)) fail("--shadowed-ratio must be in [0, 1)");
  if (!(min_highlight_fraction > 0 && min_highlight_fraction <= 1))
    fail("--min-highlight-fraction must be in (0, 1]");
  if (loss != "huber" && loss != "cauchy" && loss != "none")
    fail("--loss must be huber, cauchy or none");
  if (!(loss_scale > 0)) fail("--loss-scale must be positive");
  if (supersample < 1 || supersample > 8) fail("--supersample must be 1..8");
  if (max_iterations < 1) fail("--max-iterations must be at least 1");
  if (!(min_parallax_deg >= 0)) fail("--min-parallax must not be negative");
  if (threads < 0) fail("--threads must not be negative");
  if (!(hint_tolerance_px >= 0 && hint_tolerance_fraction >= 0) ||
      !(hint_tolerance_px > 0 || hint_tolerance_fraction > 0))
    fail("--hint-tolerance must be positive (pixels and/or a percentage of the radius)");
  if (!(min_ok_fraction >= 0 && min_ok_fraction <= 1)) fail("--min-ok-fraction must be in [0, 1]");
  if (!(rim_blur_px >= 0 && rim_blur_px <= 6))
    fail("--rim-blur must be in [0, 6] pixels (0: measured from the images)");
  for (const Eigen::Vector3d& s : spheres)
    if (!s.allFinite() || !(s.z() > 0))
      fail("--sphere needs a finite centre and a positive radius");
  for (const cv::Rect& r : regions)
    if (r.width <= 0 || r.height <= 0) fail("--region needs a positive width and height");
}

Capture WithoutImages(const Capture& capture, const std::vector<std::string>& names) {
  Capture kept = capture;
  kept.images.clear();
  std::vector<bool> used(names.size(), false);
  for (const CaptureImage& im : capture.images) {
    const auto it = std::find(names.begin(), names.end(), im.path.filename().string());
    if (it == names.end())
      kept.images.push_back(im);
    else
      used[static_cast<size_t>(it - names.begin())] = true;
  }
  for (size_t k = 0; k < names.size(); ++k)
    if (!used[k])
      throw UsageError("lights: --drop '" + names[k] + "': no image of that name in the capture");
  return kept;
}

LightsResult FindLights(const Capture& full_capture, const LightsOptions& o) {
  using namespace lights;
  o.Check();
  const Capture capture = WithoutImages(full_capture, o.drop);
  const auto start = std::chrono::steady_clock::now();
  if (capture.images.empty())
    throw InputError(o.drop.empty() ? "lights: the capture lists no images"
                                    : "lights: --drop left no images");
  std::vector<std::filesystem::path> paths;
  for (const CaptureImage& im : capture.images) paths.push_back(im.path);
  const cv::Mat first = ReadImage(paths.front());
  LightsResult result;
  result.image_size = first.size();
  result.focal_length_px = capture.focal_length_px.value_or(0);
  LightsSummary& summary = result.summary;
  const LinearDecoder decoder(LightsEncoding(capture, first.depth()), first.depth());
  summary.encoding = decoder.encoding().Name() + " (" + decoder.encoding().source + ")";
  Photometry photometry;
  photometry.encoding = decoder.encoding();
  photometry.quantum = decoder.QuantumAtBlack();
  ValidMasks masks(capture, first.size());
  CameraModel camera;
  camera.focal_px = result.focal_length_px;
  camera.principal_px = Eigen::Vector2d((first.cols - 1) / 2.0, (first.rows - 1) / 2.0);
  std::vector<SphereWork> spheres;
  std::vector<Eigen::Vector3d> hints = o.spheres;  // --sphere replaces the manifest's hints.
  if (hints.empty())
    for (const SphereHint& h : capture.spheres)
      hints.emplace_back(h.center_px.x(), h.center_px.y(), h.radius_px);
  if (hints.empty() || o.detect || !o.regions.empty()) {
    spheres = DetectPass(paths, first.size(), first.depth(), masks, o, &summary, &result.detection);
  } else {
    for (const Eigen::Vector3d& h : hints) {
      if (!(h.z() >= 2))
        throw InputError("sphere hint " + Describe(h) + ": the radius must be at least 2 px");
      spheres.push_back(StartAt(h, true, o));
    }
  }
  ClipEvidence clip;
  CropPass(paths, first.size(), decoder, masks, o, &spheres, &clip, &summary);
  const ClipLevel level = EstimateClipLevel(clip, first.depth());
  summary.clip_level = level.level;
  summary.clip_depth_levels = level.depth_levels;
  summary.clip_note = level.note;
  photometry.saturation = std::isfinite(level.level) ? decoder.Linear(level.level) : level.level;
  const double detect_scale =
      result.detection.median.empty() ? 1 : DetectScale(first.size(), o.min_radius_px);
  OutlinePass(paths, first.size(), decoder, masks, camera, photometry, detect_scale, o, &spheres,
              &summary);
  FindHighlights(&spheres, o, photometry.saturation, &summary);
  ApplyHandHighlights(capture, &spheres);
  size_t found = 0;
  for (const SphereWork& s : spheres)
    for (const HighlightObservation& h : s.obs) found += h.found;
  for (const CaptureImage& im : capture.images) found += im.light_by_hand;
  if (found == 0)
    throw InputError("lights: no highlight on the sphere" +
                     std::string(spheres.size() > 1 ? "s" : "") + " in any of the " +
                     std::to_string(paths.size()) + " images");
  result.images.resize(paths.size());
  for (size_t i = 0; i < paths.size(); ++i) result.images[i].path = paths[i];
  for (SphereWork& s : spheres) {
    for (size_t i = 0; i < paths.size(); ++i)
      s.status.push_back(StatusOf(s.obs[i], s.typical_peak, o));
    SolveSphere(s, camera, o, photometry, &result);
  }
  CombineSpheres(camera, o, &result);
  ApplyHandLights(capture, &result);
  Summarise(&result, &spheres);
  summary.dropped = static_cast<int>(full_capture.images.size() - capture.images.size());
  summary.seconds_total = SecondsSince(start);
  return result;
}

}  // namespace ptm
