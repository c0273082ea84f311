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

// The sums of one Gauss-Newton step: J^T J's upper triangle, J^T e, then the moments of R and P
// (count, sums, sums of squares, sum of products).
constexpr int kJtj = 15, kMoments = kJtj + 5, kSums = kMoments + 6;

// Correlation coefficient from the moments (count, sum r, sum p, sum r^2, sum p^2, sum rp).
double Correlation(const double* m) {
  if (m[0] < 2) return 0;
  const double vr = m[3] - m[1] * m[1] / m[0], vp = m[4] - m[2] * m[2] / m[0];
  const double cov = m[5] - m[1] * m[2] / m[0];
  return vr > 0 && vp > 0 ? cov / std::sqrt(vr * vp) : 0;
}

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
  double score = 0;
  for (int step = 0; step < o.steps; ++step) {
    // R over the box: roi pixel q' is reference pixel q' + roi.tl.
    cv::warpAffine(grey, warped, ToMat(Shift(-roi.x, -roi.y) * t, 2), roi.size(),
                   kInterpolation, cv::BORDER_REPLICATE);
    Gradients(warped, &wgx, &wgy);
    // J^T J (its upper triangle, row-major) and J^T e, and the moments of R and P for the
    // score; summed per row in float, the rows in double.
    double sums[kSums] = {};
    for (int y = 0; y < roi.height; ++y) {
      const uint8_t* u = use.ptr<uint8_t>(y);
      const float *r = warped.ptr<float>(y), *p = pred.ptr<float>(y);
      const float *ax = wgx.ptr<float>(y), *ay = wgy.ptr<float>(y);
      const float *bx = pgx.ptr<float>(y), *by = pgy.ptr<float>(y);
      double row[kSums] = {};
      const float dy = static_cast<float>(y - cy);
      for (int x = 0; x < roi.width; ++x) {
        if (!u[x]) continue;
        const float gx = 0.5f * (ax[x] + bx[x]), gy = 0.5f * (ay[x] + by[x]);
        const float dx = static_cast<float>(x - cx);
        // d/d(shift) of R(D^-1 q) = -g; d/d(angle) = -g . (-dy, dx); then gain and offset.
        double j[5];
        if (o.rotation) j[0] = gx * dy - gy * dx, j[1] = -gx, j[2] = -gy, j[3] = r[x], j[4] = 1;
        else j[0] = -gx, j[1] = -gy, j[2] = r[x], j[3] = 1, j[4] = 0;
        const float e = r[x] - p[x];
        for (int a = 0, k = 0; a < 5; ++a) {
          for (int b = a; b < 5; ++b) row[k++] += j[a] * j[b];
          row[kJtj + a] += j[a] * e;
        }
        row[kMoments] += 1, row[kMoments + 1] += r[x], row[kMoments + 2] += p[x];
        row[kMoments + 3] += r[x] * r[x], row[kMoments + 4] += p[x] * p[x];
        row[kMoments + 5] += r[x] * p[x];
      }
      for (int k = 0; k < kSums; ++k) sums[k] += row[k];
    }
    Eigen::Matrix<double, 5, 5> jtj;
    Eigen::Matrix<double, 5, 1> jte;
    for (int a = 0, k = 0; a < 5; ++a) {
      for (int b = a; b < 5; ++b, ++k) jtj(a, b) = jtj(b, a) = sums[k];
      jte(a) = sums[kJtj + a];
    }
    score = Correlation(sums + kMoments);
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
  // The score of the last step's start, which the last (small) step hardly changes: another
  // resampling for it would cost a sixth of the alignment.
  result.score = score;
  result.converged = true;
  result.reference_from_image = t;
  return result;
}

}  // namespace ptm::reg
