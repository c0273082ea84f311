#include "register/align.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kMargin = 3;          // Pixels around the trusted box (gradients read one beyond).
constexpr int kMinPixels = 64;      // Fewer trusted pixels: nothing to align on.
constexpr double kMaxStepPx = 10;   // A step moving a corner further has diverged.
constexpr int kInterpolation = cv::INTER_CUBIC;  // Linear measured 1.5x the error.

cv::Matx33d Shift(double x, double y) { return {1, 0, x, 0, 1, y, 0, 0, 1}; }

// Central differences, no smoothing (smoothing would blur untrusted pixels into trusted ones).
void Gradients(const cv::Mat& m, cv::Mat* gx, cv::Mat* gy) {
  cv::Sobel(m, *gx, CV_32F, 1, 0, 1, 0.5, 0, cv::BORDER_REPLICATE);
  cv::Sobel(m, *gy, CV_32F, 0, 1, 1, 0.5, 0, cv::BORDER_REPLICATE);
}
}  // namespace

AlignResult AlignToPrediction(const cv::Mat& grey, const cv::Mat& prediction, const cv::Mat& trusted,
                              const cv::Matx33d& start, const AlignOptions& o) {
  AlignResult result;
  result.reference_from_image = start;
  const cv::Rect all(0, 0, prediction.cols, prediction.rows);
  const cv::Rect box = cv::boundingRect(trusted);
  const cv::Rect roi =
      cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin, box.height + 2 * kMargin) & all;
  if (cv::countNonZero(trusted(roi)) < kMinPixels) {
    result.reason = "too few trusted pixels to align on";
    return result;
  }
  const cv::Mat pred = prediction(roi), use = trusted(roi);
  cv::Mat pgx, pgy, warped, wgx, wgy;
  Gradients(pred, &pgx, &pgy);
  // Rotations about the middle of the box, so rotation and shift are nearly independent.
  const double cx = (roi.width - 1) / 2.0, cy = (roi.height - 1) / 2.0;
  const int unknowns = o.rotation ? 5 : 4;
  cv::Matx33d t = start;
  for (int step = 0; step < o.steps; ++step) {
    // R over the box: roi pixel q' is reference pixel q' + roi.tl.
    cv::warpAffine(grey, warped, ToMat(Shift(-roi.x, -roi.y) * t, 2), roi.size(),
                   kInterpolation, cv::BORDER_REPLICATE);
    Gradients(warped, &wgx, &wgy);
    Eigen::Matrix<double, 5, 5> jtj = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> jte = Eigen::Matrix<double, 5, 1>::Zero();
    for (int y = 0; y < roi.height; ++y) {
      const uint8_t* u = use.ptr<uint8_t>(y);
      const float *r = warped.ptr<float>(y), *p = pred.ptr<float>(y);
      const float *ax = wgx.ptr<float>(y), *ay = wgy.ptr<float>(y);
      const float *bx = pgx.ptr<float>(y), *by = pgy.ptr<float>(y);
      for (int x = 0; x < roi.width; ++x) {
        if (!u[x]) continue;
        const double gx = 0.5 * (ax[x] + bx[x]), gy = 0.5 * (ay[x] + by[x]);
        const double dx = x - cx, dy = y - cy;
        // d/d(shift) of R(D^-1 q) = -g; d/d(angle) = -g . (-dy, dx); then gain and offset.
        Eigen::Matrix<double, 5, 1> j;
        if (o.rotation) j << gx * dy - gy * dx, -gx, -gy, r[x], 1;
        else j << -gx, -gy, r[x], 1, 0;
        const double e = r[x] - p[x];
        jtj.noalias() += j * j.transpose();
        jte += j * e;
      }
    }
    Eigen::VectorXd delta = -jtj.topLeftCorner(unknowns, unknowns).ldlt().solve(jte.head(unknowns));
    if (!delta.allFinite()) {
      result.reason = "alignment step is not finite (no texture under the trusted pixels)";
      return result;
    }
    const double angle = o.rotation ? delta(0) : 0;
    const double sx = o.rotation ? delta(1) : delta(0), sy = o.rotation ? delta(2) : delta(1);
    const double c = std::cos(angle), s = std::sin(angle);
    // D: rotation by `angle` about the box middle (reference pixels), then the shift.
    const double px = cx + roi.x, py = cy + roi.y;
    const cv::Matx33d d(c, -s, px - c * px + s * py + sx, s, c, py - s * px - c * py + sy, 0, 0, 1);
    const cv::Matx33d next = d * t;
    const double moved = CornerDisplacement(next, t, grey.size()).max_px;
    if (!(moved < kMaxStepPx)) {
      result.reason = "alignment diverged (a step moved the corners " + std::to_string(moved) + " px)";
      return result;
    }
    t = next;
    result.steps = step + 1;
    if (moved < o.tolerance_px) break;
  }
  // The score: correlation of R and P over the trusted pixels at the answer.
  cv::warpAffine(grey, warped, ToMat(Shift(-roi.x, -roi.y) * t, 2), roi.size(), cv::INTER_CUBIC,
                 cv::BORDER_REPLICATE);
  cv::Scalar mr, sr, mp, sp;
  cv::meanStdDev(warped, mr, sr, use);
  cv::meanStdDev(pred, mp, sp, use);
  const double cov = cv::mean((warped - mr[0]).mul(pred - mp[0]), use)[0];
  result.score = sr[0] > 0 && sp[0] > 0 ? cov / (sr[0] * sp[0]) : 0;
  result.converged = true;
  result.reference_from_image = t;
  return result;
}

}  // namespace ptm::reg
