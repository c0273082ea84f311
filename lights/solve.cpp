// After the closed-form highlights: the refinement, combining spheres, the summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>
#include <vector>

#include "capture/codecs/image_io.h"
#include "lights/checks.h"
#include "lights/image_stack.h"
#include "lights/refine.h"
#include "lights/triangulate.h"
#include "lights/work.h"

namespace ptm::lights {
namespace {

// Spheres whose lights differ by more than this must be explained by a near lamp (their refined
// lights are good to a few tenths of a degree).
constexpr double kMaxSphereDisagreementDeg = 2.0;
// Their rays then pass within this share of the lamp's distance of one point (1.1 degrees).
constexpr double kMaxRayMissFraction = 0.02;

int Rank(LightStatus s) {
  switch (s) {
    case LightStatus::kOk:
      return 0;
    case LightStatus::kShadowed:
      return 1;
    case LightStatus::kAmbiguous:
      return 2;
    case LightStatus::kSuspect:
      return 3;
    case LightStatus::kNoHighlight:
      return 4;
  }
  return 4;
}

// The refinement problem from the closed form: images with a highlight only.
RefineProblem BuildProblem(const SphereWork& s, const CameraModel& camera, const Photometry& ph,
                           const std::vector<Eigen::Vector3d>& closed, std::vector<size_t>* index) {
  RefineProblem p;
  p.camera = camera;
  p.geom = s.outline.geom;
  p.geom_covariance =
      s.hint_stands
          ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * std::pow(HintSigmaPx(s.trust_px), 2))
          : s.rim.covariance;
  p.saturation = ph.saturation;
  p.diffuse_background = s.diffuse;
  p.blur_px = s.hint_stands ? 0 : s.rim.blur_px;
  p.pixel_sigma_floor = std::max(1e-6, ph.quantum / std::sqrt(12.0));
  std::vector<double> noise;
  for (size_t i = 0; i < s.obs.size(); ++i) {
    const HighlightObservation& h = s.obs[i];
    if (!h.found || s.by_hand[i]) continue;  // A person's highlight is kept as given.
    RefineImage im;
    im.grey = &s.greys[i];
    im.median = &s.median;
    im.offset = s.crop.tl();
    im.centroid_px = h.best.centroid_px;
    im.blob_radius_px = h.best.radius_px;
    im.light = closed[i];
    im.peak = h.best.peak;
    im.background = h.shading_removed ? h.ambient : h.background;
    im.diffuse = h.diffuse;
    im.saturated = h.best.saturated > 0;
    im.saturated_px = h.best.saturated;
    p.images.push_back(im);
    index->push_back(i);
    noise.push_back(h.noise);
  }
  std::nth_element(noise.begin(), noise.begin() + static_cast<long>(noise.size() / 2), noise.end());
  p.pixel_sigma = noise.empty() ? 0.01 : noise[noise.size() / 2];
  return p;
}

void Refine(const SphereWork& s, const CameraModel& camera, const LightsOptions& o,
            const Photometry& ph, const std::vector<Eigen::Vector3d>& closed, SphereFit* fit,
            std::vector<SphereLight>* lights, LightsSummary* summary) {
  std::vector<size_t> index;
  const RefineProblem problem = BuildProblem(s, camera, ph, closed, &index);
  if (problem.images.empty()) return;
  RefineOptions ro;
  ro.loss = o.loss;
  ro.loss_scale = o.loss_scale;
  ro.supersample = o.supersample;
  ro.max_iterations = o.max_iterations;
  ro.threads = ThreadCount(o.threads);
  const RefineResult r = RefineSphere(problem, ro);
  fit->geom = r.geom;
  for (int k = 0; k < 3; ++k)
    fit->geom_sigma[k] = std::sqrt(std::max(0.0, r.geom_covariance(k, k)));
  for (size_t k = 0; k < index.size(); ++k) {
    if (!r.refined[k]) continue;
    SphereLight& l = (*lights)[index[k]];
    l.direction = r.lights[k];
    l.uncertainty_deg = r.uncertainty_deg[k];
    l.refined = true;
  }
  char line[320];
  std::snprintf(line, sizeof(line),
                "sphere %d: %d iterations, cost %.4g -> %.4g over %d residuals, sigma pixel %.4f, "
                "%.3f s + covariance %.3f s%s",
                summary->spheres, r.iterations, r.initial_cost, r.final_cost, r.residuals,
                r.pixel_sigma, r.seconds_solve, r.seconds_covariance,
                r.covariance_ok
                    ? ""
                    : " (some lights' uncertainty unknown: their pixels do not determine them)");
  summary->refine_report += std::string(summary->refine_report.empty() ? "" : "; ") + line;
  if (!r.covariance_ok) summary->warnings.push_back(std::string("lights: ") + line);
  summary->seconds_refine += r.seconds_solve;
  summary->seconds_covariance += r.seconds_covariance;
  summary->refined = true;
}

}  // namespace

void SolveSphere(const SphereWork& s, const CameraModel& camera, const LightsOptions& o,
                 const Photometry& ph, LightsResult* result) {
  SphereFit fit;
  fit.geom = fit.geom_closed = s.outline.geom;
  fit.from_hint = s.from_hint;
  if (s.from_hint) fit.hint = s.start;
  if (s.rim.edges.size() >= 12) fit.rim = s.rim.geom;
  fit.hint_stands = s.hint_stands;
  fit.circle_note = s.circle_note;
  fit.blur_px = s.rim.blur_px;
  fit.edge_points = static_cast<int>(s.outline.edges.size());
  fit.edge_rays = s.outline.rays_inside;
  fit.edge_rms_px = s.outline.rms_px;
  fit.composite = s.outline.composite;
  fit.crop = s.crop;
  fit.trust_px = s.trust_px;
  fit.confidence = s.confidence;
  fit.at_trust_edge = s.at_trust_edge;
  const size_t n = s.obs.size();
  std::vector<Eigen::Vector3d> closed(n, Eigen::Vector3d::UnitZ());
  std::vector<SphereLight> lights(n);
  for (size_t i = 0; i < n; ++i) {
    const HighlightObservation& h = s.obs[i];
    SphereLight& l = lights[i];
    l.status = s.status[i];
    l.blobs = h.blobs;
    l.by_hand = s.by_hand[i];
    if (l.by_hand) l.reason = "highlight given by hand";
    if (!h.found) continue;
    l.has_direction = true;
    l.centroid_px = h.best.centroid_px;
    l.peak = h.best.peak;
    l.saturated_px = h.best.saturated;
    closed[i] = MirrorDirection(camera, fit.geom_closed, h.best.centroid_px);
    l.direction = l.direction_closed = closed[i];
    l.uncertainty_deg = std::nan("");
  }
  if (o.refine) Refine(s, camera, o, ph, closed, &fit, &lights, &result->summary);
  for (size_t i = 0; i < n; ++i)
    if (lights[i].has_direction)
      lights[i].highlight_px = HighlightPixel(camera, fit.geom, lights[i].direction);
  CheckSphere(s, camera, o, result->summary.refined, &fit, &lights);
  if (fit.suspect)
    result->summary.warnings.push_back("sphere " + std::to_string(result->summary.spheres) + ": " +
                                       fit.reason + "; its lights are suspect");
  for (size_t i = 0; i < n; ++i) result->images[i].spheres.push_back(lights[i]);
  result->spheres.push_back(fit);
  ++result->summary.spheres;
}

// How much of two spheres' errors they share, estimated over the capture: for images where
// both give an ok light with a stated deviation, the mean squared angle between their lights
// against what independent errors of those deviations give, E d^2 = sa^2 + sb^2 - 2 rho sa sb
// (the deviations are the worst axis's: independent errors anywhere between one-dimensional
// and isotropic give rho <= 0, so no share is made up). One lamp seen by two balls of one material
// through one lens gives both the same model error (the lobe's shape under a blur: 20 px balls
// agreed to 0.05-0.1 deg where each was 0.3 off), which averaging them does not reduce. Near lamps
// (parallax) and a wrong sphere make the lights differ more, and rho is then 0. In [0, 1]; 0 with
// fewer than kMinPairs images to say it.
constexpr int kMinPairs = 4;
double SharedSphereError(const LightsResult& result, size_t a, size_t b) {
  double d2 = 0, independent = 0, cross = 0;
  int pairs = 0;
  for (const ImageLight& im : result.images) {
    if (im.spheres.size() <= std::max(a, b)) continue;
    const SphereLight &la = im.spheres[a], &lb = im.spheres[b];
    if (la.status != LightStatus::kOk || lb.status != LightStatus::kOk || la.by_hand ||
        lb.by_hand || !(la.uncertainty_deg > 0) || !(lb.uncertainty_deg > 0))
      continue;
    d2 += std::pow(AngleDeg(la.direction, lb.direction), 2);
    independent += std::pow(la.uncertainty_deg, 2) + std::pow(lb.uncertainty_deg, 2);
    cross += 2 * la.uncertainty_deg * lb.uncertainty_deg;
    ++pairs;
  }
  if (pairs < kMinPairs || !(cross > 0)) return 0;
  return std::clamp((independent - d2) / cross, 0.0, 1.0);
}

void CombineSpheres(const CameraModel& camera, const LightsOptions& o, LightsResult* result) {
  const size_t count = result->spheres.size();
  std::vector<std::vector<double>> rho(count, std::vector<double>(count, 0.0));
  for (size_t a = 0; a < count; ++a)
    for (size_t b = a + 1; b < count; ++b) rho[a][b] = rho[b][a] = SharedSphereError(*result, a, b);
  for (ImageLight& im : result->images) {
    int best = 4;
    bool hand = false;
    for (const SphereLight& s : im.spheres)
      best = std::min(best, Rank(s.status)), hand |= s.by_hand;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double weights = 0;
    bool all_known = true;
    std::vector<Ray> rays;
    std::vector<std::pair<size_t, double>> used;  // Sphere, its deviation (degrees).
    for (size_t k = 0; k < im.spheres.size(); ++k) {
      const SphereLight& s = im.spheres[k];
      if (Rank(s.status) != best || !s.has_direction || s.by_hand != hand) continue;
      im.status = s.status;
      im.by_hand = s.by_hand;
      if (im.reason.empty()) im.reason = s.reason;
      const bool known = std::isfinite(s.uncertainty_deg) && s.uncertainty_deg > 0;
      all_known &= known;
      const double w = known ? 1 / (s.uncertainty_deg * s.uncertainty_deg) : 1;
      sum += w * s.direction;
      weights += w;
      used.emplace_back(k, s.uncertainty_deg);
      if (s.status == LightStatus::kOk) {
        const Eigen::Vector3d& geom = result->spheres[k].geom;
        Eigen::Vector3d n, v;
        const Eigen::Vector2d px = HighlightPixel(camera, geom, s.direction);
        SurfaceAt<double>(camera, geom.data(), px.x(), px.y(), &n, &v);
        rays.push_back({SurfacePoint3d(camera, geom, n), s.direction});
      }
    }
    if (weights == 0) {
      im.status = LightStatus::kNoHighlight;
      im.reason.clear();
      continue;
    }
    im.has_direction = true;
    im.light_in_camera = sum.normalized();
    // The weighted mean's deviation, the spheres' shared error included: sum over pairs of
    // w_i w_j rho_ij s_i s_j (w normalised; rho_ii = 1), 1 / sqrt(sum 1 / s^2) when none is shared.
    double variance = 0;
    for (const auto& [i, si] : used)
      for (const auto& [j, sj] : used)
        variance += (i == j ? 1.0 : rho[i][j]) * si * sj / (si * si * sj * sj * weights * weights);
    im.uncertainty_deg = all_known ? std::sqrt(variance) : std::nan("");
    const Triangulation t = TriangulateLight(rays, o.min_parallax_deg);
    im.parallax_deg = t.parallax_deg;
    if (t.ok) im.position = t.position, im.position_rms = t.rms;
    // Two clear spheres are two estimates of one lamp: they agree (a distant lamp), or their
    // rays meet at its position (a near one). Otherwise one of them is wrong.
    if (rays.size() >= 2 && t.parallax_deg > kMaxSphereDisagreementDeg) {
      double distance = 0;
      for (const Ray& r : rays) distance += (t.position - r.origin).norm() / rays.size();
      const bool meet = t.ok && t.rms <= kMaxRayMissFraction * distance;
      if (!meet && im.status == LightStatus::kOk) {
        char reason[200];
        std::snprintf(reason, sizeof(reason),
                      "its spheres disagree by %.1f deg and their rays do not meet at a lamp "
                      "(%s): one of the spheres is wrong",
                      t.parallax_deg, t.ok ? "they miss it by too much" : "no point ahead of both");
        im.status = LightStatus::kSuspect;
        im.reason = reason;
        im.position.reset();
      }
    }
  }
}

void ApplyHandLights(const Capture& capture, LightsResult* result) {
  for (size_t i = 0; i < capture.images.size(); ++i) {
    const CaptureImage& c = capture.images[i];
    if (!c.light_by_hand) continue;
    ImageLight& im = result->images[i];
    im.status = LightStatus::kOk;
    im.reason = "light given by hand";
    im.by_hand = true;
    im.has_direction = true;
    im.light_in_camera = c.light_in_camera->normalized();
    im.uncertainty_deg = std::nan("");
    im.position.reset();
  }
}

void Summarise(LightsResult* result, std::vector<SphereWork>* spheres) {
  LightsSummary& s = result->summary;
  s.images = static_cast<int>(result->images.size());
  double sum_u = 0, sum_change = 0;
  int n_u = 0, n_change = 0;
  for (const ImageLight& im : result->images) {
    s.ok += im.status == LightStatus::kOk;
    s.shadowed += im.status == LightStatus::kShadowed;
    s.ambiguous += im.status == LightStatus::kAmbiguous;
    s.no_highlight += im.status == LightStatus::kNoHighlight;
    s.suspect += im.status == LightStatus::kSuspect;
    s.by_hand += im.by_hand;
    s.positions += im.position.has_value();
    if (im.has_direction && std::isfinite(im.uncertainty_deg)) {
      sum_u += im.uncertainty_deg, ++n_u;
      s.max_uncertainty_deg = std::max(s.max_uncertainty_deg, im.uncertainty_deg);
    }
    for (const SphereLight& l : im.spheres) {
      if (!l.has_direction || !s.refined) continue;
      const double change = AngleDeg(l.direction, l.direction_closed);
      sum_change += change, ++n_change;
      s.max_refine_change_deg = std::max(s.max_refine_change_deg, change);
    }
  }
  s.mean_uncertainty_deg = n_u ? sum_u / n_u : 0;
  s.mean_refine_change_deg = n_change ? sum_change / n_change : 0;
  if (result->spheres.size() == 1)
    s.warnings.push_back(
        "one sphere gives each image a direction but no lamp position: `ptm fit` takes the lamps "
        "as distant, every pixel lit along the direction seen at the sphere. For a hand-held "
        "flash or a dome add a second sphere, or give `ptm fit --dome-diameter`");
  for (SphereWork& w : *spheres) result->crops.push_back(std::move(w.greys));
}

}  // namespace ptm::lights
