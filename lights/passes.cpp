// Detection and the spheres' crops (passes.h).
#include "lights/passes.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "capture/codecs/image_io.h"
#include "lights/checks.h"
#include "lights/detect.h"

namespace ptm::lights {
namespace {

constexpr double kDetectStackBytes = 512e6;
constexpr size_t kMaxAlternates = 3;  // Per sphere: each costs one more read of the images.

std::vector<int> EvenlySpaced(int count, int most) {
  std::vector<int> which;
  const int n = std::min(count, std::max(1, most));
  for (int k = 0; k < n; ++k) which.push_back(static_cast<int>(static_cast<long>(k) * count / n));
  return which;
}

}  // namespace

std::string Describe(const Eigen::Vector3d& g) {
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "centre (%.1f, %.1f), radius %.1f px", g.x(), g.y(), g.z());
  return buffer;
}

SphereWork StartAt(const Eigen::Vector3d& geom, bool from_hint, const LightsOptions& o) {
  SphereWork w;
  w.start = geom;
  w.from_hint = from_hint;
  w.trust_px = TrustRadius(geom.z(), o);
  return w;
}

std::vector<SphereWork> DetectPass(const std::vector<std::filesystem::path>& paths, cv::Size size,
                                   int depth, ValidMasks& masks, const LightsOptions& o,
                                   LightsSummary* summary, DetectionView* view) {
  const double scale = DetectScale(size, o.min_radius_px);
  // At most kDetectStackBytes of downsampled copies (16-bit): fewer images for huge ones.
  const double per_image = 2.0 * (size.width * scale) * (size.height * scale);
  const int most =
      std::max(8, std::min(o.detect_images, static_cast<int>(kDetectStackBytes / per_image)));
  const std::vector<int> which = EvenlySpaced(static_cast<int>(paths.size()), most);
  std::vector<cv::Mat> stack(which.size());
  std::vector<int> slot(paths.size(), -1);
  for (size_t k = 0; k < which.size(); ++k)
    slot[static_cast<size_t>(which[k])] = static_cast<int>(k);
  const DecodeTimes t =
      ForEachImage(paths, which, size, o.threads, "lights: find spheres", o.quiet,
                   [&](int i, const cv::Mat& image) {
                     stack[static_cast<size_t>(slot[static_cast<size_t>(i)])] =
                         GreyDownsampled(image, scale, masks.Of(static_cast<size_t>(i)));
                   });
  summary->seconds_decode += t.decode_s;
  summary->seconds_per_image_ms += 1000 * t.process_s / static_cast<double>(which.size());
  const auto t0 = std::chrono::steady_clock::now();
  DetectOptions d;
  d.max_spheres = o.max_spheres;
  d.min_radius_px = o.min_radius_px;
  d.max_radius_px = o.max_radius_px;
  d.regions = o.regions;
  d.min_highlight_fraction = o.min_highlight_fraction;
  d.min_highlight_contrast = o.min_highlight_contrast;
  d.max_highlight_area = o.max_highlight_area;
  d.depth = depth;
  DetectReport report;
  const std::vector<DetectedSphere> found = DetectSpheres(stack, scale, size, d, &report);
  summary->seconds_detect = SecondsSince(t0);
  view->median = report.median;
  view->scale = scale;
  for (const DetectedSphere& c : report.scored) {
    bool kept = false;
    for (const DetectedSphere& f : found) kept |= f.geom == c.geom;
    view->candidates.push_back({c.geom, c.highlight_fraction, c.edge_support, c.score, kept});
  }
  if (found.empty()) {
    std::string why = "no glossy sphere found in " + std::to_string(which.size()) + " images (" +
                      std::to_string(report.candidates) + " candidate circles";
    if (report.best_rejected.geom.z() > 0) {
      char buffer[160];
      std::snprintf(buffer, sizeof(buffer),
                    "; the best, %s, showed a highlight in %.0f%% of images and a rim on %.0f%% of "
                    "its outline",
                    Describe(report.best_rejected.geom).c_str(),
                    100 * report.best_rejected.highlight_fraction,
                    100 * report.best_rejected.edge_support);
      why += buffer;
    }
    throw InputError(
        why +
        "); add a sphere hint (\"spheres\": [{\"center_px\": [x, y], \"radius_px\": r}]) "
        "to the manifest or narrow the search with --region");
  }
  std::vector<SphereWork> spheres;
  // One circle proposed again (by the other composite or stretch): within 5% of its radius.
  const auto same = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return (a.head<2>() - b.head<2>()).norm() < 0.05 * a.z() &&
           std::abs(a.z() - b.z()) < 0.05 * a.z();
  };
  for (const DetectedSphere& s : found) {
    spheres.push_back(StartAt(s.geom, false, o));
    spheres.back().confidence = s.score;
    // The good candidates it overlapped and no other kept sphere did (report.scored is best
    // first), one of each circle (the composites and stretches propose one circle repeatedly).
    for (const DetectedSphere& c : report.scored) {
      if (!IsGoodCandidate(c, d) || !CirclesOverlap(c.geom, s.geom) ||
          spheres.back().alternates.size() >= kMaxAlternates)
        continue;
      bool taken = same(s.geom, c.geom);
      for (const DetectedSphere& f : found)
        taken |= CirclesOverlap(c.geom, f.geom) && f.geom != s.geom;
      for (const SphereWork::Alternate& a : spheres.back().alternates)
        taken |= same(a.geom, c.geom);
      if (!taken) spheres.back().alternates.push_back({c.geom, c.score});
    }
  }
  return spheres;
}

void CropPass(const std::vector<std::filesystem::path>& paths, cv::Size size,
              const LinearDecoder& decoder, ValidMasks& masks, const LightsOptions& o,
              std::vector<SphereWork>* spheres, ClipEvidence* clip, LightsSummary* summary) {
  for (SphereWork& s : *spheres) {
    const double margin = std::max(8.0, 0.35 * s.start.z());
    const double half = s.start.z() + margin;
    const cv::Rect rect(static_cast<int>(std::floor(s.start.x() - half)),
                        static_cast<int>(std::floor(s.start.y() - half)),
                        static_cast<int>(std::ceil(2 * half)) + 1,
                        static_cast<int>(std::ceil(2 * half)) + 1);
    s.crop = rect & cv::Rect(0, 0, size.width, size.height);
    if (s.crop.area() == 0)
      throw InputError("sphere hint " + Describe(s.start) + " lies outside the images");
    s.greys.assign(paths.size(), cv::Mat());
  }
  std::vector<int> all(paths.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<ClipEvidence> evidence(paths.size());
  const DecodeTimes t =
      ForEachImage(paths, all, size, o.threads, "lights: read images", o.quiet,
                   [&](int i, const cv::Mat& image) {
                     const cv::Mat mask = masks.Of(static_cast<size_t>(i));
                     for (SphereWork& s : *spheres) {
                       cv::Mat grey = GreyCrop(image, s.crop);
                       MaskInvalid(mask, s.crop, &grey);
                       if (clip)
                         AddClipEvidence(grey, image.depth(), &evidence[static_cast<size_t>(i)]);
                       decoder.Apply(&grey);
                       s.greys[static_cast<size_t>(i)] = grey;
                     }
                   });
  if (clip)
    for (const ClipEvidence& e : evidence) clip->Merge(e);
  summary->seconds_decode += t.decode_s;
  summary->seconds_per_image_ms += 1000 * t.process_s / static_cast<double>(paths.size());
}

}  // namespace ptm::lights
