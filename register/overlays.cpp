#include "register/overlays.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "capture/base/atomic_file.h"
#include "capture/base/progress.h"
#include "register/prepare.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kTile = 24;          // Checkerboard tile side, working pixels.
constexpr int kThumb = 240;        // Contact sheet thumbnail width.
constexpr size_t kSheetMax = 400;  // Most images on the contact sheet.
constexpr int kCaption = 22;       // Caption strip height.
constexpr size_t kReasonChars = 44;  // Of a reason on the contact sheet (0.36 scale fits 240 px).
const cv::Scalar kGreen(60, 200, 60), kOrange(30, 140, 250), kRed(40, 40, 230),
    kBackground(30, 30, 30);
const cv::Vec3b kInvalidTint(200, 40, 200);  // Magenta: pixels its validity mask leaves out.
constexpr double kTintWeight = 0.55;

cv::Scalar StatusColour(RegisterStatus s) {
  // Suspect and failed are both red: neither is in capture.json (suspect unless --keep-flagged).
  return s == RegisterStatus::kOk ? kGreen : s == RegisterStatus::kFallback ? kOrange : kRed;
}

float Percentile(const cv::Mat& m, double q) {
  std::vector<float> v(m.begin<float>(), m.end<float>());
  if (v.empty()) return 1;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

// Display: each image scaled so its 99th percentile is white, then display gamma.
cv::Mat Display(const cv::Mat& grey) {
  cv::Mat d;
  cv::pow(cv::max(grey / std::max(Percentile(grey, 0.99), 1e-3f), 0.0), 1 / 2.2, d);
  d.convertTo(d, CV_8U, 255);
  return d;
}

cv::Mat Registered(const RegisterResult& r, size_t i) {
  const cv::Mat& grey = r.working[i];
  const cv::Matx33d m = ScaleTransform(r.images[i].reference_from_image, r.summary.working_scale);
  cv::Mat out;
  cv::warpPerspective(grey, out, cv::Mat(m), grey.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  return out;
}

cv::Mat Captioned(const cv::Mat& bgr, const std::string& text, const cv::Scalar& colour) {
  cv::Mat out(bgr.rows + kCaption, std::max(bgr.cols, 320), CV_8UC3, kBackground);
  bgr.copyTo(out(cv::Rect(0, kCaption, bgr.cols, bgr.rows)));
  cv::putText(out, text, cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
  return out;
}

// " valid 62%" (magenta: the rest), or nothing without a mask.
std::string ValidText(const ImageRegistration& im) {
  if (im.valid_mask.empty()) return "";
  char text[32];
  std::snprintf(text, sizeof(text), " valid %.0f%%", 100 * im.valid_fraction);
  return text;
}

// The pixels image i's validity mask leaves out, tinted (nothing without a mask).
void TintInvalid(const RegisterResult& r, size_t i, cv::Mat* bgr) {
  if (i >= r.valid_working.size() || r.valid_working[i].empty() ||
      r.valid_working[i].size() != bgr->size())
    return;
  const cv::Mat& valid = r.valid_working[i];
  for (int y = 0; y < bgr->rows; ++y)
    for (int x = 0; x < bgr->cols; ++x)
      if (!valid.at<uint8_t>(y, x)) {
        cv::Vec3b& p = bgr->at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c)
          p[c] =
              cv::saturate_cast<uint8_t>((1 - kTintWeight) * p[c] + kTintWeight * kInvalidTint[c]);
      }
}

std::string Caption(const RegisterResult& r, size_t i) {
  const ImageRegistration& im = r.images[i];
  char text[160];
  if (im.turntable_deg)
    std::snprintf(text, sizeof(text), "#%zu %s %.2f deg score %.3f %s", i,
                  im.path.filename().string().c_str(), *im.turntable_deg, im.score,
                  ToString(im.status).c_str());
  else
    std::snprintf(text, sizeof(text), "#%zu %s score %.3f %s", i,
                  im.path.filename().string().c_str(), im.score, ToString(im.status).c_str());
  return text + ValidText(im);
}
}  // namespace

cv::Mat DrawChecker(const RegisterResult& r, size_t i) {
  const cv::Mat ref = Display(r.working[static_cast<size_t>(r.summary.reference)]);
  const cv::Mat reg = r.images[i].status == RegisterStatus::kFailed ? Display(r.working[i])
                                                                    : Display(Registered(r, i));
  cv::Mat out = ref.clone();
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x)
      if (((x / kTile) + (y / kTile)) % 2) out.at<uint8_t>(y, x) = reg.at<uint8_t>(y, x);
  cv::Mat bgr;
  cv::cvtColor(out, bgr, cv::COLOR_GRAY2BGR);
  TintInvalid(r, i, &bgr);
  return Captioned(bgr, Caption(r, i), StatusColour(r.images[i].status));
}

cv::Mat DrawDifference(const RegisterResult& r, size_t i) {
  const cv::Mat ref = Represent(r.working[static_cast<size_t>(r.summary.reference)],
                                Representation::kGradient);
  const cv::Mat reg = Represent(Registered(r, i), Representation::kGradient);
  // Gradients of the log image: a full-scale edge is about 1; 0.5 is already a strong one.
  cv::Mat diff = cv::abs(ref - reg) * (255.0 / 0.5), eight, heat;
  diff.convertTo(eight, CV_8U);
  cv::applyColorMap(eight, heat, cv::COLORMAP_INFERNO);
  return Captioned(heat, Caption(r, i) + " |grad ref - grad reg|", StatusColour(r.images[i].status));
}

cv::Mat DrawMatches(const RegisterResult& r, size_t i) {
  const ImageRegistration& im = r.images[i];
  const cv::Mat a = Display(r.working[i]);
  const cv::Mat b = Display(r.working[static_cast<size_t>(r.summary.reference)]);
  cv::Mat both, bgr;
  cv::hconcat(a, b, both);
  cv::cvtColor(both, bgr, cv::COLOR_GRAY2BGR);
  const double s = r.summary.working_scale;
  auto work = [&](const cv::Point2f& p) {
    return cv::Point2d(s * (p.x + 0.5) - 0.5, s * (p.y + 0.5) - 0.5);
  };
  for (size_t k = 0; k < im.inliers_image_px.size(); ++k) {
    const cv::Point2d p = work(im.inliers_image_px[k]);
    const cv::Point2d q = work(im.inliers_reference_px[k]) + cv::Point2d(a.cols, 0);
    cv::line(bgr, p, q, cv::Scalar(40, 220, 240), 1, cv::LINE_AA);
    cv::circle(bgr, p, 3, kGreen, 1, cv::LINE_AA);
    cv::circle(bgr, q, 3, kGreen, 1, cv::LINE_AA);
  }
  char text[96];
  std::snprintf(text, sizeof(text), " features: %d inliers of %d matches", im.feature_inliers,
                im.feature_matches);
  return Captioned(bgr, Caption(r, i) + text, StatusColour(im.status));
}

cv::Mat DrawContactSheet(const RegisterResult& r) {
  const size_t n = std::min(r.images.size(), kSheetMax);
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  std::vector<cv::Mat> thumbs;
  int cell_h = 0;
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat c = DrawChecker(r, i);
    cv::Mat t;
    const double f = static_cast<double>(kThumb) / c.cols;
    cv::resize(c(cv::Rect(0, kCaption, c.cols, c.rows - kCaption)), t,
               cv::Size(kThumb, std::max(1, static_cast<int>((c.rows - kCaption) * f))), 0, 0,
               cv::INTER_AREA);
    cv::Mat cell(t.rows + 2 * kCaption, kThumb, CV_8UC3, kBackground);
    t.copyTo(cell(cv::Rect(0, 2 * kCaption, t.cols, t.rows)));
    const ImageRegistration& im = r.images[i];
    char line1[96], line2[96];
    std::snprintf(line1, sizeof(line1), "#%zu %s%s", i, im.path.filename().string().c_str(),
                  ValidText(im).c_str());
    if (im.turntable_deg)
      std::snprintf(line2, sizeof(line2), "%.2f deg  %.3f  %s", *im.turntable_deg, im.score,
                    ToString(im.status).c_str());
    else
      std::snprintf(line2, sizeof(line2), "score %.3f  %s", im.score, ToString(im.status).c_str());
    const cv::Scalar colour = StatusColour(im.status);
    cv::putText(cell, line1, cv::Point(4, 15), cv::FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv::LINE_AA);
    cv::putText(cell, line2, cv::Point(4, 37), cv::FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv::LINE_AA);
    if (im.status != RegisterStatus::kOk) {
      // The reason's start on a dark band at the bottom (the whole of it is on stderr and in
      // registration.json).
      std::string why = im.reason.substr(0, im.reason.find(" ("));
      if (why.size() > kReasonChars) why = why.substr(0, kReasonChars - 3) + "...";
      cv::rectangle(cell, cv::Rect(0, cell.rows - 20, cell.cols, 20), kBackground, cv::FILLED);
      cv::putText(cell, why, cv::Point(4, cell.rows - 6), cv::FONT_HERSHEY_SIMPLEX, 0.36, colour, 1,
                  cv::LINE_AA);
      cv::rectangle(cell, cv::Rect(0, 0, cell.cols, cell.rows), colour, 3);
    }
    cell_h = std::max(cell_h, cell.rows);
    thumbs.push_back(cell);
  }
  const int rows = (static_cast<int>(n) + columns - 1) / std::max(1, columns);
  cv::Mat sheet(std::max(1, rows) * cell_h, std::max(1, columns) * kThumb, CV_8UC3, kBackground);
  for (size_t k = 0; k < thumbs.size(); ++k) {
    const int row = static_cast<int>(k) / columns, col = static_cast<int>(k) % columns;
    thumbs[k].copyTo(sheet(cv::Rect(col * kThumb, row * cell_h, thumbs[k].cols, thumbs[k].rows)));
  }
  return sheet;
}

int WriteOverlays(const std::filesystem::path& dir, const RegisterResult& r, bool quiet) {
  EnsureDirectory(dir);
  int written = 0;
  Progress progress("register: overlays", static_cast<long>(r.images.size()), quiet);
  cv::parallel_for_(cv::Range(0, static_cast<int>(r.images.size())), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      const size_t i = static_cast<size_t>(k);
      char prefix[32];
      std::snprintf(prefix, sizeof(prefix), "%03zu_", i);
      const std::string stem = prefix + r.images[i].path.stem().string();
      WriteImageAtomic(dir / (stem + "_checker.png"), DrawChecker(r, i));
      if (r.images[i].status != RegisterStatus::kFailed)
        WriteImageAtomic(dir / (stem + "_diff.png"), DrawDifference(r, i));
      if (!r.images[i].inliers_image_px.empty())
        WriteImageAtomic(dir / (stem + "_matches.png"), DrawMatches(r, i));
      progress.Advance();
    }
  });
  for (size_t i = 0; i < r.images.size(); ++i) {
    written += 1 + (r.images[i].status != RegisterStatus::kFailed) +
               !r.images[i].inliers_image_px.empty();
  }
  WriteImageAtomic(dir / "contact_sheet.png", DrawContactSheet(r));
  return written + 1;
}

}  // namespace ptm::reg
