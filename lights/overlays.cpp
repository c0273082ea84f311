#include "lights/overlays.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/progress.h"

namespace ptm::lights {
namespace {

constexpr int kShift = 4;  // Sub-pixel drawing: coordinates carry 4 fractional bits.
constexpr double kFix = 1 << kShift;

const cv::Scalar kGreen(60, 200, 60), kBlue(200, 120, 40), kRed(40, 40, 230), kYellow(40, 220, 240),
    kCyan(220, 200, 40), kOrange(30, 140, 250), kMagenta(200, 60, 200), kGrey(150, 150, 150);

cv::Scalar StatusColour(LightStatus s) {
  switch (s) {
    case LightStatus::kOk:
      return kGreen;
    case LightStatus::kShadowed:
      return kOrange;
    case LightStatus::kAmbiguous:
      return kMagenta;
    case LightStatus::kSuspect:
      return kRed;
    case LightStatus::kNoHighlight:
      return kGrey;
  }
  return kGrey;
}

// Maps an image pixel to the enlarged crop (pixel centres stay centres), fixed point.
struct View {
  cv::Point2d origin;
  double zoom;
  cv::Point At(double x, double y) const {
    return {static_cast<int>(std::lround(((x - origin.x + 0.5) * zoom - 0.5) * kFix)),
            static_cast<int>(std::lround(((y - origin.y + 0.5) * zoom - 0.5) * kFix))};
  }
  int Length(double px) const { return static_cast<int>(std::lround(px * zoom * kFix)); }
};

void Circle(cv::Mat& img, const View& v, const Eigen::Vector3d& g, const cv::Scalar& colour,
            int thickness) {
  cv::circle(img, v.At(g.x(), g.y()), v.Length(g.z()), colour, thickness, cv::LINE_AA, kShift);
}

void Cross(cv::Mat& img, const View& v, const Eigen::Vector2d& p, const cv::Scalar& colour) {
  const int a = static_cast<int>(6 * kFix);
  const cv::Point c = v.At(p.x(), p.y());
  cv::line(img, c - cv::Point(a, 0), c + cv::Point(a, 0), colour, 1, cv::LINE_AA, kShift);
  cv::line(img, c - cv::Point(0, a), c + cv::Point(0, a), colour, 1, cv::LINE_AA, kShift);
}

std::string Caption(size_t image, const SphereLight& l) {
  char text[96];
  if (!l.has_direction) {
    std::snprintf(text, sizeof(text), "#%zu %s", image, ToString(l.status).c_str());
  } else {
    const Eigen::Vector3d d = l.direction.normalized();
    const double el = std::asin(std::clamp(d.z(), -1.0, 1.0)) * 180 / std::numbers::pi;
    const double az = std::atan2(d.y(), d.x()) * 180 / std::numbers::pi;
    std::snprintf(text, sizeof(text), "#%zu %s%s el %.1f az %.1f +-%.2f", image,
                  ToString(l.status).c_str(), l.by_hand ? " (by hand)" : "", el, az,
                  l.uncertainty_deg);
  }
  return text;
}

cv::Mat SpherePanel(const LightsResult& r, size_t sphere, size_t image) {
  const SphereFit& fit = r.spheres[sphere];
  const SphereLight& l = r.images[image].spheres[sphere];
  const cv::Mat& grey = r.crops[sphere][image];
  cv::Mat display;
  cv::pow(cv::max(grey, 0.0), 1 / 2.2, display);
  display.convertTo(display, CV_8U, 255);
  const double zoom = std::clamp(std::ceil(280.0 / std::max(1, grey.cols)), 1.0, 8.0);
  cv::Mat big, panel;
  cv::resize(display, big, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  cv::cvtColor(big, panel, cv::COLOR_GRAY2BGR);
  const View v{cv::Point2d(fit.crop.x, fit.crop.y), zoom};
  // The hint (magenta) and the rim the images show (blue) beside the circle used (green).
  if (fit.from_hint) Circle(panel, v, fit.hint, kMagenta, 1);
  if (fit.rim.z() > 0) Circle(panel, v, fit.rim, kBlue, 1);
  Circle(panel, v, fit.geom, fit.suspect ? kRed : kGreen, 1);
  if (fit.trust_px > 0) {  // The trust region's band of radii, about the fitted centre.
    for (double dr : {-fit.trust_px, fit.trust_px})
      Circle(panel, v, fit.geom + Eigen::Vector3d(0, 0, dr), fit.at_trust_edge ? kOrange : kGrey,
             1);
  }
  if (l.has_direction) {
    const Eigen::Vector3d d = l.direction.normalized();
    const Eigen::Vector2d tip(fit.geom.x() + fit.geom.z() * d.x(),
                              fit.geom.y() - fit.geom.z() * d.y());
    cv::arrowedLine(panel, v.At(fit.geom.x(), fit.geom.y()), v.At(tip.x(), tip.y()), kCyan, 1,
                    cv::LINE_AA, kShift, 0.05);
    cv::circle(panel, v.At(l.centroid_px.x(), l.centroid_px.y()), static_cast<int>(5 * kFix),
               kYellow, 1, cv::LINE_AA, kShift);
    Cross(panel, v, l.highlight_px, kRed);
    if (l.by_hand) {  // A person's highlight: a white diamond.
      const cv::Point c = v.At(l.centroid_px.x(), l.centroid_px.y());
      const int a = static_cast<int>(8 * kFix);
      const std::vector<cv::Point> diamond{c + cv::Point(0, -a), c + cv::Point(a, 0),
                                           c + cv::Point(0, a), c + cv::Point(-a, 0)};
      cv::polylines(panel, diamond, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA, kShift);
    }
  }
  // Which circle is used and why, then the reason when the status is not ok, on lines of
  // their own under the caption.
  std::vector<std::string> reason, circle;
  const int width = std::max(panel.cols, 300), chars = std::max(20, (width - 8) / 7);
  const std::string note = "circle: " + fit.circle_note +
                           (fit.from_hint ? " (hint magenta" : " (") +
                           (fit.rim.z() > 0 ? (fit.from_hint ? ", rim blue)" : "rim blue)") : ")");
  for (size_t at = 0; at < note.size(); at += chars)
    circle.push_back(note.substr(at, static_cast<size_t>(chars)));
  for (size_t at = 0; l.status != LightStatus::kOk && at < l.reason.size(); at += chars)
    reason.push_back(l.reason.substr(at, static_cast<size_t>(chars)));
  const int top = 22 + 16 * static_cast<int>(circle.size() + reason.size());
  cv::Mat captioned(panel.rows + top, width, CV_8UC3, cv::Scalar(30, 30, 30));
  panel.copyTo(captioned(cv::Rect(0, top, panel.cols, panel.rows)));
  cv::putText(captioned, Caption(image, l), cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              StatusColour(l.status), 1, cv::LINE_AA);
  for (size_t k = 0; k < circle.size(); ++k)
    cv::putText(captioned, circle[k], cv::Point(4, 32 + 16 * static_cast<int>(k)),
                cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
  for (size_t k = 0; k < reason.size(); ++k)
    cv::putText(captioned, reason[k], cv::Point(4, 32 + 16 * static_cast<int>(circle.size() + k)),
                cv::FONT_HERSHEY_SIMPLEX, 0.38, StatusColour(l.status), 1, cv::LINE_AA);
  return captioned;
}

}  // namespace

cv::Mat DrawImageOverlay(const LightsResult& result, size_t image) {
  std::vector<cv::Mat> panels;
  int height = 0;
  for (size_t s = 0; s < result.spheres.size(); ++s) {
    panels.push_back(SpherePanel(result, s, image));
    height = std::max(height, panels.back().rows);
  }
  for (cv::Mat& p : panels)
    if (p.rows < height)
      cv::copyMakeBorder(p, p, 0, height - p.rows, 0, 0, cv::BORDER_CONSTANT,
                         cv::Scalar(30, 30, 30));
  cv::Mat out;
  cv::hconcat(panels, out);
  return out;
}

cv::Mat DrawPolarPlot(const LightsResult& result, int size) {
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Point2d c(size / 2.0, size / 2.0);
  const double radius = 0.44 * size;
  auto at = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((c.x + x * radius) * kFix)),
                     static_cast<int>(std::lround((c.y - y * radius) * kFix)));
  };
  for (double el : {0.0, 30.0, 60.0}) {
    const double r = std::cos(el * std::numbers::pi / 180) * radius;
    cv::circle(img, at(0, 0), static_cast<int>(r * kFix), kGrey, 1, cv::LINE_AA, kShift);
    const double t =
        -70 * std::numbers::pi / 180;  // Labels down the lower right, clear of the axes.
    cv::putText(img, std::to_string(static_cast<int>(el)),
                cv::Point(static_cast<int>(c.x + r * std::cos(t)) + 3,
                          static_cast<int>(c.y - r * std::sin(t)) - 3),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, kGrey, 1, cv::LINE_AA);
  }
  for (int a = 0; a < 360; a += 45) {
    const double t = a * std::numbers::pi / 180;
    cv::line(img, at(0, 0), at(std::cos(t), std::sin(t)), cv::Scalar(225, 225, 225), 1, cv::LINE_AA,
             kShift);
  }
  cv::putText(img, "+x", cv::Point(static_cast<int>(c.x + radius) + 4, static_cast<int>(c.y) + 14),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "+y (up)",
              cv::Point(static_cast<int>(c.x) + 4, static_cast<int>(c.y - radius) - 6),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (size_t i = 0; i < result.images.size(); ++i) {
    const ImageLight& im = result.images[i];
    if (!im.has_direction) continue;
    const Eigen::Vector3d d = im.light_in_camera.normalized();
    const cv::Scalar colour = StatusColour(im.status);
    cv::circle(img, at(d.x(), d.y()), static_cast<int>(4 * kFix), colour,
               d.z() >= 0 ? cv::FILLED : 1, cv::LINE_AA, kShift);
    cv::putText(img, std::to_string(i), at(d.x(), d.y()) / kFix + cv::Point(5, -4),
                cv::FONT_HERSHEY_SIMPLEX, 0.3, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  cv::putText(img,
              "from above: ok green, shadowed orange, ambiguous magenta, suspect red; hollow: "
              "below horizon",
              cv::Point(8, size - 10), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  return img;
}

cv::Mat DrawDetection(const LightsResult& result) {
  const DetectionView& d = result.detection;
  if (d.median.empty()) return {};
  cv::Mat grey, bgr;
  cv::pow(cv::max(d.median, 0.0), 1 / 2.2, grey);
  grey.convertTo(grey, CV_8U, 255);
  const double zoom = std::clamp(800.0 / std::max(grey.cols, grey.rows), 1.0, 4.0);
  cv::resize(grey, grey, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  const View v{cv::Point2d(0, 0), zoom * d.scale};
  constexpr size_t kMostRejected = 24;  // Beyond these the picture is unreadable.
  size_t rejected = 0;
  for (auto it = d.candidates.rbegin(); it != d.candidates.rend(); ++it) {  // Best drawn last.
    if (!it->kept && d.candidates.rend() - it > static_cast<long>(kMostRejected)) continue;
    rejected += !it->kept;
    const Eigen::Vector3d& g = it->geom;  // Full-resolution pixels; View scales them.
    Circle(bgr, v, g, it->kept ? kGreen : kGrey, it->kept ? 2 : 1);
    char label[96];
    std::snprintf(label, sizeof(label), "%s %.2f (rim %.0f%%, highlights %.0f%%)",
                  it->kept ? "kept" : "", it->score, 100 * it->edge_support,
                  100 * it->highlight_fraction);
    const cv::Point at = v.At(g.x() - g.z() * 0.7, g.y() - g.z() * 0.7) / kFix;
    if (it->kept || it->score > 0)
      cv::putText(bgr, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.4, it->kept ? kGreen : kGrey, 1,
                  cv::LINE_AA);
  }
  cv::Mat out(bgr.rows + 22, bgr.cols, CV_8UC3, cv::Scalar(30, 30, 30));
  bgr.copyTo(out(cv::Rect(0, 22, bgr.cols, bgr.rows)));
  char caption[160];
  std::snprintf(caption, sizeof(caption),
                "detection: median of the images; kept green, %zu best rejected grey (of %zu)",
                rejected, d.candidates.size());
  cv::putText(out, caption, cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  return out;
}

int WriteOverlays(const std::filesystem::path& dir, const LightsResult& result, bool quiet) {
  EnsureDirectory(dir);
  const size_t n = result.images.size();
  constexpr size_t kSheetMax = 400;
  constexpr int kThumb = 200;
  const int columns =
      static_cast<int>(std::ceil(std::sqrt(static_cast<double>(std::min(n, kSheetMax)))));
  std::vector<cv::Mat> thumbs;
  Progress progress("lights: overlays", static_cast<long>(n), quiet);
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat overlay = DrawImageOverlay(result, i);
    char name[32];
    std::snprintf(name, sizeof(name), "%03zu_", i);
    WriteImageAtomic(dir / (name + result.images[i].path.stem().string() + ".png"), overlay);
    if (i < kSheetMax) {
      cv::Mat t;
      const double s = static_cast<double>(kThumb) / overlay.cols;
      cv::resize(overlay, t, cv::Size(kThumb, std::max(1, static_cast<int>(overlay.rows * s))), 0,
                 0, cv::INTER_AREA);
      thumbs.push_back(t);
    }
    progress.Advance();
  }
  WriteImageAtomic(dir / "polar.png", DrawPolarPlot(result));
  int written = static_cast<int>(n) + 1;
  const cv::Mat detection = DrawDetection(result);
  if (!detection.empty()) WriteImageAtomic(dir / "detection.png", detection), ++written;
  if (!thumbs.empty()) {
    int cell_h = 0;
    for (const cv::Mat& t : thumbs) cell_h = std::max(cell_h, t.rows);
    const int rows = static_cast<int>((thumbs.size() + static_cast<size_t>(columns) - 1) /
                                      static_cast<size_t>(columns));
    cv::Mat sheet(rows * cell_h, columns * kThumb, CV_8UC3, cv::Scalar(30, 30, 30));
    for (size_t k = 0; k < thumbs.size(); ++k) {
      const int r = static_cast<int>(k) / columns, col = static_cast<int>(k) % columns;
      thumbs[k].copyTo(sheet(cv::Rect(col * kThumb, r * cell_h, thumbs[k].cols, thumbs[k].rows)));
    }
    WriteImageAtomic(dir / "contact_sheet.png", sheet);
    ++written;
  }
  return written;
}

}  // namespace ptm::lights
