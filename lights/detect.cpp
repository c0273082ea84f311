#include "lights/detect.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "lights/highlight.h"
#include "lights/image_stack.h"
#include "lights/outline.h"

namespace ptm::lights {
namespace {

constexpr int kMaxCandidatesPerComposite = 40;  // Hough circles scored, by votes.
constexpr double kMinConcentration = 0.7;       // See HighlightFraction.
// A sphere's rim is a circle to a fraction of a (detection) pixel; textured objects that fool the
// Hough transform are not. Edge points farther than this RMS from their fitted circle fail.
constexpr double kMaxRimRms = 0.35;
// At least this share of a candidate's outline must lie inside the image to judge its rim (a
// sphere centred in a corner shows a quarter of it, less the profiles cut by the border).
constexpr double kMinVisibleOutline = 0.2;

// The composite as 8 bits for the Hough transform, linearly between its extremes or through a
// log stretch that lifts what is a few levels above black (a chrome ball's faint rim against a
// dark backdrop) to a clear edge.
cv::Mat ToU8(const cv::Mat& composite, bool log_stretch) {
  cv::Mat v = composite;
  if (log_stretch) {
    constexpr double kEps = 0.01;  // Levels well below this are black; above it, log-spaced.
    cv::Mat lifted = cv::max(composite, 0.0) / kEps + 1;
    cv::log(lifted, v);
    v /= std::log(1 / kEps + 1);
  }
  double lo = 0, hi = 0;
  cv::minMaxLoc(v, &lo, &hi);
  cv::Mat u8;
  v.convertTo(u8, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -255.0 * lo / (hi - lo) : 0);
  cv::GaussianBlur(u8, u8, cv::Size(5, 5), 1.0);
  return u8;
}

// Hough circles, band by band of radius (each an octave): a small sphere competes for the
// candidate slots only with circles of its own size, not with the many large arcs a textured
// object offers.
std::vector<cv::Vec3f> HoughCandidates(const cv::Mat& u8, double min_r, double max_r) {
  std::vector<cv::Vec3f> all;
  for (double lo = min_r; lo < max_r; lo *= 2) {
    const double hi = std::min(max_r, 2 * lo + 1);
    std::vector<cv::Vec3f> circles;
    // Low thresholds (the smallest sphere's, in every band): many candidates, the rim and
    // highlight tests below do the choosing.
    const double votes = std::max(8.0, 0.5 * min_r);
    cv::HoughCircles(u8, circles, cv::HOUGH_GRADIENT, 1, std::max(3.0, lo), 80, votes,
                     static_cast<int>(std::floor(lo)), static_cast<int>(std::ceil(hi)));
    if (circles.size() > kMaxCandidatesPerComposite) circles.resize(kMaxCandidatesPerComposite);
    all.insert(all.end(), circles.begin(), circles.end());
  }
  return all;
}

// Share of images in which FindHighlight sees one clear, compact highlight inside the circle.
double HighlightFraction(const std::vector<cv::Mat>& stack, const cv::Mat& median,
                         const Eigen::Vector3d& geom, const DetectOptions& options) {
  const cv::Rect box = cv::Rect(static_cast<int>(std::floor(geom.x() - geom.z() - 1)),
                                static_cast<int>(std::floor(geom.y() - geom.z() - 1)),
                                static_cast<int>(std::ceil(2 * geom.z() + 3)),
                                static_cast<int>(std::ceil(2 * geom.z() + 3))) &
                       cv::Rect(0, 0, median.cols, median.rows);
  if (box.area() == 0) return 0;
  HighlightOptions ho;
  ho.min_contrast = options.min_highlight_contrast;
  ho.max_area = options.max_highlight_area * 2;  // Downsampling blurs the highlight.
  ho.rim_margin_px = 1;
  const cv::Mat med = median(box);
  int hits = 0;
  cv::Mat grey;
  for (const cv::Mat& image : stack) {
    image(box).convertTo(grey, CV_32F, 1.0 / 65535);
    const HighlightObservation obs = FindHighlight(grey, med, box.tl(), geom, ho);
    // A glossy sphere's image: one compact blob holds nearly all that rose above the median.
    if (obs.found && !obs.ambiguous && obs.plateaus == 0 && obs.concentration >= kMinConcentration)
      ++hits;
  }
  return static_cast<double>(hits) / static_cast<double>(stack.size());
}

// The share of rays with a clear rim near the circle, once the circle is refitted to them;
// 0 when the rim points do not lie on a circle. Updates `geom` to the refit.
double EdgeSupport(const cv::Mat& median, int depth, Eigen::Vector3d* geom) {
  OutlineOptions oo;
  oo.min_contrast = RimContrastThreshold(median, depth, oo.min_contrast);
  const Composite comp{median, {0, 0}, "median"};
  const double rays = std::clamp(std::round(2 * std::numbers::pi * geom->z()), 64.0, 2880.0);
  const double search = std::max(1.5, 0.15 * geom->z());
  const auto pts = FindEdgePoints(comp, *geom, search, EdgeMethod::kCrossing, oo, nullptr);
  if (pts.size() < 12) return 0;
  // Robustly from the candidate: the band's other edges (a stand, a table edge, a reflected
  // edge inside a chrome ball) carry no weight once the rim's circle stands out.
  std::vector<Eigen::Vector2d> band, kept;
  Eigen::Vector3d fit;
  try {
    fit = FitCircleAnchored(pts, *geom, search, &band);
    double median = 0;  // Then from the circle most of them agree on, as the outline does.
    fit = LeastMedianCircle(band, fit, &median);
    fit = FitCircleAnchored(band, fit, std::max(1.0, 2 * kMaxRimRms), &kept);
  } catch (const NumericalError&) {
    return 0;
  }
  if (kept.size() < 12) return 0;
  std::vector<double> residuals;
  for (const Eigen::Vector2d& p : kept) residuals.push_back((p - fit.head<2>()).norm() - fit.z());
  if (RobustSigma(residuals) > kMaxRimRms || std::abs(fit.z() - geom->z()) > 0.2 * geom->z())
    return 0;
  *geom = fit;
  int inside = 0;
  const auto again = FindEdgePoints(comp, *geom, std::max(1.5, 0.1 * geom->z()),
                                    EdgeMethod::kCrossing, oo, nullptr, &inside);
  // A sphere cut by the border is judged on the part of its outline inside the image, when
  // that is enough of it to be a circle rather than an arc of anything.
  if (inside < kMinVisibleOutline * rays) return 0;
  int on_rim = 0;
  for (const Eigen::Vector2d& p : again)
    on_rim += std::abs((p - geom->head<2>()).norm() - geom->z()) < std::max(1.0, 2 * kMaxRimRms);
  return static_cast<double>(on_rim) / inside;
}

bool InRegions(const Eigen::Vector3d& geom, const std::vector<cv::Rect>& regions) {
  if (regions.empty()) return true;
  for (const cv::Rect& r : regions)
    if (geom.x() >= r.x && geom.y() >= r.y && geom.x() < r.x + r.width && geom.y() < r.y + r.height)
      return true;
  return false;
}

}  // namespace

bool IsGoodCandidate(const DetectedSphere& s, const DetectOptions& options) {
  return s.highlight_fraction >= options.min_highlight_fraction &&
         s.edge_support >= options.min_edge_support;
}

bool CirclesOverlap(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a.head<2>() - b.head<2>()).norm() < a.z() + b.z();
}

double DetectScale(cv::Size image_size, double min_radius_px) {
  const double longer = std::max(image_size.width, image_size.height);
  const double scale = std::max(1024.0 / longer, 6.0 / std::max(1.0, min_radius_px));
  return 1.0 / DownsampleFactor(std::min(1.0, scale));
}

std::vector<DetectedSphere> DetectSpheres(const std::vector<cv::Mat>& stack, double scale,
                                          cv::Size image_size, const DetectOptions& options,
                                          DetectReport* report) {
  const cv::Mat median = MedianImage(stack) / 65535.0;
  const cv::Mat maximum = MaxImage(stack) / 65535.0;
  const double max_full = options.max_radius_px > 0
                              ? options.max_radius_px
                              : std::min(image_size.width, image_size.height) / 2.0;
  const double min_r = std::max(3.0, options.min_radius_px * scale),
               max_r = std::max(min_r + 1, max_full * scale);
  std::vector<DetectedSphere> scored;
  std::vector<cv::Vec3f> proposals;
  for (const cv::Mat* composite : {&median, &maximum}) {
    for (bool log_stretch : {false, true}) {
      for (const cv::Vec3f& c : HoughCandidates(ToU8(*composite, log_stretch), min_r, max_r)) {
        // The same circle proposed twice (by both stretches, or both composites) is scored once.
        bool duplicate = false;
        for (const cv::Vec3f& q : proposals)
          duplicate |= std::hypot(c[0] - q[0], c[1] - q[1]) < 1 && std::abs(c[2] - q[2]) < 1;
        if (!duplicate) proposals.push_back(c);
      }
    }
  }
  for (const cv::Vec3f& c : proposals) {
    DetectedSphere s;
    s.geom = Eigen::Vector3d(c[0], c[1], c[2]);
    const Eigen::Vector3d full((s.geom.x() + 0.5) / scale - 0.5, (s.geom.y() + 0.5) / scale - 0.5,
                               s.geom.z() / scale);
    if (!InRegions(full, options.regions)) continue;
    ++report->candidates;
    Eigen::Vector3d on_max = s.geom;
    s.edge_support = EdgeSupport(median, options.depth, &s.geom);
    const double max_support = EdgeSupport(maximum, options.depth, &on_max);
    if (max_support > s.edge_support) s.edge_support = max_support, s.geom = on_max;
    // The centre must be in the image (a sphere mostly outside it is of little use).
    if (s.geom.x() < 0 || s.geom.y() < 0 || s.geom.x() > median.cols - 1 ||
        s.geom.y() > median.rows - 1)
      s.edge_support = 0;
    s.highlight_fraction =
        s.edge_support > 0 ? HighlightFraction(stack, median, s.geom, options) : 0;
    s.score = s.highlight_fraction * s.edge_support;
    s.geom = Eigen::Vector3d((s.geom.x() + 0.5) / scale - 0.5, (s.geom.y() + 0.5) / scale - 0.5,
                             s.geom.z() / scale);
    scored.push_back(s);
  }
  std::sort(scored.begin(), scored.end(),
            [](const DetectedSphere& a, const DetectedSphere& b) { return a.score > b.score; });
  report->scored = scored;
  report->median = median;
  std::vector<DetectedSphere> kept;
  for (const DetectedSphere& s : scored) {
    const bool good = IsGoodCandidate(s, options);
    bool overlaps = false;
    for (const DetectedSphere& k : kept) overlaps |= CirclesOverlap(s.geom, k.geom);
    if (overlaps) continue;
    if (!good || static_cast<int>(kept.size()) >= options.max_spheres) {
      const DetectedSphere& b = report->best_rejected;
      if (b.geom.z() == 0 || s.score > b.score ||
          (s.score == b.score &&
           s.highlight_fraction + s.edge_support > b.highlight_fraction + b.edge_support))
        report->best_rejected = s;
      continue;
    }
    kept.push_back(s);
  }
  return kept;
}

}  // namespace ptm::lights
