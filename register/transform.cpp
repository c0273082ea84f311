#include "register/transform.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ptm::reg {

cv::Matx33d TurntableReferenceFromImage(double angle_deg, const Eigen::Vector2d& center_px) {
  const double a = angle_deg * std::numbers::pi / 180, c = std::cos(a), s = std::sin(a);
  const double cx = center_px.x(), cy = center_px.y();
  // q = R (p - centre) + centre, R = [c -s; s c] in pixel coordinates (see the header).
  return {c, -s, cx - c * cx + s * cy, s, c, cy - s * cx - c * cy, 0, 0, 1};
}

Eigen::Vector3d RotateAboutZ(const Eigen::Vector3d& v, double angle_deg) {
  const double a = angle_deg * std::numbers::pi / 180, c = std::cos(a), s = std::sin(a);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

cv::Matx33d ScaleTransform(const cv::Matx33d& m, double scale) {
  // Working pixel w and full pixel f: w = scale (f + 0.5) - 0.5.
  const cv::Matx33d to_work(scale, 0, 0.5 * scale - 0.5, 0, scale, 0.5 * scale - 0.5, 0, 0, 1);
  return to_work * m * to_work.inv();
}

cv::Matx33d PyramidTransform(const cv::Matx33d& m, double scale) {
  const cv::Matx33d s(scale, 0, 0, 0, scale, 0, 0, 0, 1);
  return s * m * s.inv();
}

double RotationDeg(const cv::Matx33d& m) {
  // Pixel coordinates: [c -s; s c] is +angle (y up), see the header.
  return std::atan2(m(1, 0) - m(0, 1), m(0, 0) + m(1, 1)) * 180 / std::numbers::pi;
}

cv::Point2d Apply(const cv::Matx33d& m, const cv::Point2d& p) {
  const double w = m(2, 0) * p.x + m(2, 1) * p.y + m(2, 2);
  return {(m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2)) / w,
          (m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2)) / w};
}

CornerError CornerDisplacement(const cv::Matx33d& a, const cv::Matx33d& b, cv::Size size) {
  const double x1 = size.width - 1, y1 = size.height - 1;
  CornerError e;
  for (const cv::Point2d& p : {cv::Point2d(0, 0), cv::Point2d(x1, 0), cv::Point2d(0, y1),
                               cv::Point2d(x1, y1)}) {
    const double d = cv::norm(Apply(a, p) - Apply(b, p));
    e.mean_px += d / 4;
    e.max_px = std::max(e.max_px, d);
  }
  return e;
}

cv::Matx33d FromMat(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  cv::Matx33d out = cv::Matx33d::eye();
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = d.at<double>(r, c);
  return out;
}

cv::Mat ToMat(const cv::Matx33d& m, int rows) {
  cv::Mat out(rows, 3, CV_64F);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

}  // namespace ptm::reg
