// The reflective-sphere model shared by the closed form, the Ceres refinement, the overlays and
// the synthetic renderer, written once as templates so Ceres can differentiate it.
//
// Frames (design.md): pixels (col, row) with the centre of the top-left pixel at (0, 0), rows
// growing down; directions x right, y UP the image, z toward the camera.
//
// A sphere is three numbers, geom = {cx, cy, r}: the image of its centre and its image radius,
// in pixels.
//  * Orthographic camera (the default): the viewer is along +z everywhere, the outline is the
//    circle of radius r about (cx, cy), and pixel p sees the normal
//    ((px - cx) / r, -(py - cy) / r, sqrt(1 - ...)).
//  * Perspective camera (focal length f px, principal point at the image centre): the camera is
//    at the origin looking along -z; (cx, cy) is where the ray through the sphere's centre meets
//    the image and alpha = atan(r / f) is the half-angle of the cone of rays that graze it (the
//    outline is that cone exactly; it images as a circle of radius r on the axis and as a
//    slightly elongated ellipse off it). The sphere is scaled to radius 1, its centre at distance
//    1 / sin(alpha) along that ray.
// The light is the mirror reflection of the view vector about the normal: l = 2 (n.v) n - v.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace ptm::lights {

struct CameraModel {
  double focal_px = 0;                 // 0: orthographic.
  Eigen::Vector2d principal_px{0, 0};  // Image centre ((w - 1) / 2, (h - 1) / 2).
  bool perspective() const { return focal_px > 0; }
};

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// The unit ray from the camera through pixel (x, y), perspective only (points into the scene).
template <typename T>
Vec3<T> PixelRay(const CameraModel& cam, const T& x, const T& y) {
  Vec3<T> d((x - cam.principal_px.x()) / cam.focal_px, -(y - cam.principal_px.y()) / cam.focal_px,
            T(-1));
  return d / d.norm();
}

// The sphere's centre, camera at the origin, radius 1 (perspective only).
template <typename T>
Vec3<T> SphereCentre3d(const CameraModel& cam, const T* geom) {
  using std::atan;
  using std::sin;
  const T sin_alpha = sin(atan(geom[2] / cam.focal_px));
  return PixelRay(cam, geom[0], geom[1]) / sin_alpha;
}

// The unit normal and view vector (surface toward the camera) at pixel (x, y). Returns false
// when the pixel misses the sphere; the normal is then clamped onto the outline so optimisers
// see a continuous function.
template <typename T>
bool SurfaceAt(const CameraModel& cam, const T* geom, const T& x, const T& y, Vec3<T>* normal,
               Vec3<T>* view) {
  using std::sqrt;
  if (!cam.perspective()) {
    const T dx = (x - geom[0]) / geom[2], dy = -(y - geom[1]) / geom[2];
    T nz2 = T(1) - dx * dx - dy * dy;
    const bool inside = nz2 > T(0);
    if (nz2 < T(1e-8)) nz2 = T(1e-8);
    *normal = Vec3<T>(dx, dy, sqrt(nz2));  // Unit, but where clamped onto the outline.
    *view = Vec3<T>(T(0), T(0), T(1));
    return inside;
  }
  const Vec3<T> d = PixelRay(cam, x, y);
  const Vec3<T> c = SphereCentre3d(cam, geom);
  const T b = d.dot(c);
  T disc = b * b - c.squaredNorm() + T(1);
  const bool inside = disc > T(0);
  if (disc < T(1e-12)) disc = T(1e-12);
  const T t = b - sqrt(disc);
  *normal = t * d - c;
  *normal /= normal->norm();
  *view = -d;
  return inside;
}

template <typename T>
Vec3<T> Reflect(const Vec3<T>& normal, const Vec3<T>& view) {
  return T(2) * normal.dot(view) * normal - view;
}

// Signed distance of an outline point from the model's outline, in pixels (positive outside).
// Perspective: the angle between the point's ray and the centre ray minus alpha, times f.
template <typename T>
T OutlineResidual(const CameraModel& cam, const T* geom, double ex, double ey) {
  using std::atan;
  using std::atan2;
  using std::sqrt;
  if (!cam.perspective()) {
    const T dx = T(ex) - geom[0], dy = T(ey) - geom[1];
    return sqrt(dx * dx + dy * dy) - geom[2];
  }
  const Vec3<T> d = PixelRay(cam, T(ex), T(ey));
  const Vec3<T> u = PixelRay(cam, geom[0], geom[1]);
  const T angle = atan2(d.cross(u).norm(), d.dot(u));
  return (angle - atan(geom[2] / cam.focal_px)) * cam.focal_px;
}

// The light direction reflected at pixel (x, y) of the sphere.
inline Eigen::Vector3d MirrorDirection(const CameraModel& cam, const Eigen::Vector3d& geom,
                                       const Eigen::Vector2d& px) {
  Eigen::Vector3d n, v;
  SurfaceAt<double>(cam, geom.data(), px.x(), px.y(), &n, &v);
  return Reflect<double>(n, v).normalized();
}

// The 3D point of the sphere at the normal `n`: pixels (orthographic: origin at the principal
// point, the sphere's centre at z = 0) or sphere radii (perspective: camera at the origin).
inline Eigen::Vector3d SurfacePoint3d(const CameraModel& cam, const Eigen::Vector3d& geom,
                                      const Eigen::Vector3d& n) {
  if (!cam.perspective())
    return Eigen::Vector3d(geom.x() - cam.principal_px.x(), -(geom.y() - cam.principal_px.y()), 0) +
           geom.z() * n;
  return SphereCentre3d<double>(cam, geom.data()) + n;
}

// Where on the image the sphere reflects light from `light` toward the camera (the highlight's
// centre). Orthographic: closed form; perspective: a few fixed-point steps on the view vector.
inline Eigen::Vector2d HighlightPixel(const CameraModel& cam, const Eigen::Vector3d& geom,
                                      const Eigen::Vector3d& light) {
  const Eigen::Vector3d l = light.normalized();
  if (!cam.perspective()) {
    const Eigen::Vector3d n = (l + Eigen::Vector3d::UnitZ()).normalized();
    return {geom.x() + geom.z() * n.x(), geom.y() - geom.z() * n.y()};
  }
  const Eigen::Vector3d c = SphereCentre3d<double>(cam, geom.data());
  Eigen::Vector3d v = -c.normalized();
  Eigen::Vector3d p = c;
  for (int i = 0; i < 100; ++i) {  // Converges by about 1/D per step (D: distance in radii).
    const Eigen::Vector3d next = c + (l + v).normalized();
    const bool done = (next - p).norm() < 1e-14 * c.norm();
    p = next;
    v = -p.normalized();
    if (done) break;
  }
  return {cam.principal_px.x() + cam.focal_px * p.x() / -p.z(),
          cam.principal_px.y() - cam.focal_px * p.y() / -p.z()};
}

}  // namespace ptm::lights
