// Image transforms of the register stage. Pixel coordinates are (x = column, y = row, rows grow
// downward), the centre of the top-left pixel at (0, 0), as everywhere in ptmkit. A transform
// named `b_from_a` takes a pixel of image a to image b: `reference_from_image` takes a pixel of
// an image into the reference image. All are 3x3 (affine ones have a last row of 0 0 1).
//
// Turntable: the object turns counter-clockwise in the image (y up) by `angle_deg` about
// `center_px`. The camera pixel p of a turned image sees the object point that the reference
// sees at R(-angle) (p - c) + c in y-up coordinates; in pixel coordinates (y down) that is the
// matrix [cos -sin; sin cos] of +angle. light_in_object = Rz(-angle) light_in_camera.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace ptm::reg {

// reference_from_image of a turntable image turned by `angle_deg` about `center_px`.
cv::Matx33d TurntableReferenceFromImage(double angle_deg, const Eigen::Vector2d& center_px);

// Rotates a direction about the view axis by `angle_deg` (counter-clockwise, y up).
Eigen::Vector3d RotateAboutZ(const Eigen::Vector3d& v, double angle_deg);

// The same transform at another image scale: `scale` working pixels per full-size pixel
// (0.5 for half size), with pixel centres mapped to pixel centres.
cv::Matx33d ScaleTransform(const cv::Matx33d& full_from_full, double scale);

// The same transform on a cv::pyrDown pyramid level: pixel w of a level with `scale` 2^-l is
// pixel w / scale of the full image (pyrDown keeps pixel 0 on pixel 0).
cv::Matx33d PyramidTransform(const cv::Matx33d& m, double scale);

// The rotation angle (degrees, counter-clockwise in the image, y up) of a transform's linear
// part: the turntable angle of a euclidean reference_from_image.
double RotationDeg(const cv::Matx33d& reference_from_image);

// Applies a 3x3 transform to a point (with the projective division).
cv::Point2d Apply(const cv::Matx33d& m, const cv::Point2d& p);

// Mean and largest distance between a(p) and b(p) over the four image corners (pixel centres
// of the corner pixels): the registration error measure of the benchmarks.
struct CornerError {
  double mean_px = 0, max_px = 0;
};
CornerError CornerDisplacement(const cv::Matx33d& a, const cv::Matx33d& b, cv::Size size);

// 2x3 <-> 3x3 (CV_64F matrices as OpenCV's warp and ECC functions take them).
cv::Matx33d FromMat(const cv::Mat& m);
cv::Mat ToMat(const cv::Matx33d& m, int rows);

}  // namespace ptm::reg
