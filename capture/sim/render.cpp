#include "capture/sim/render.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "capture/codecs/srgb.h"
#include "capture/sim/flare.h"
#include "capture/sim/lamp.h"
#include "capture/sim/lens_blur.h"
#include "capture/sim/random.h"
#include "capture/sim/shadow.h"
#include "capture/sim/spheres.h"

namespace ptm::sim {
namespace {
using Vec3 = Eigen::Vector3f;

Vec3 ToEigen(const cv::Vec3f& v) { return {v[0], v[1], v[2]}; }
cv::Vec3f ToCv(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Bilinear weights at (x, y), clamped to the grid (the border repeats outward).
struct Bilinear {
  int x0, y0, x1, y1;
  float fx, fy;
  Bilinear(double x, double y, int cols, int rows) {
    x = std::clamp(x, 0.0, cols - 1.0);
    y = std::clamp(y, 0.0, rows - 1.0);
    x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    x1 = std::min(x0 + 1, cols - 1), y1 = std::min(y0 + 1, rows - 1);
    fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  }
  template <class T>
  T Sample(const cv::Mat& m) const {
    T a = m.at<T>(y0, x0), b = m.at<T>(y0, x1), c = m.at<T>(y1, x0), d = m.at<T>(y1, x1);
    T top = a + (b - a) * fx, bottom = c + (d - c) * fx;
    return top + (bottom - top) * fy;
  }
};

// Blinn-Phong lobe for a viewer along +z: strength (n.h)^exponent where n.l > 0, else 0.
float Highlight(const Vec3& n, const Vec3& light, const Vec3& half, double strength,
                double exponent) {
  if (n.dot(light) <= 0) return 0;
  float nh = std::max(0.0f, n.dot(half));
  return static_cast<float>(strength * std::pow(static_cast<double>(nh), exponent));
}

Vec3 HalfVector(const Eigen::Vector3d& light) {
  return (light + Eigen::Vector3d::UnitZ()).normalized().cast<float>();
}

void ShadeObject(const Scene& scene, const PosedMaps& posed, const RenderRequest& request,
                 cv::Mat* image) {
  const Vec3 l = request.light_in_object.cast<float>(), half = HalfVector(request.light_in_object);
  const double shadow_strength = scene.shadows ? scene.shadows->strength : 0;
  // The surround is flat (normal +z), matte, static; it receives no shadows.
  cv::Vec3f surround(0, 0, 0);
  if (scene.turntable)
    surround = ToCv(scene.turntable->surround_albedo.cast<float>() *
                    static_cast<float>(std::max(0.0, request.light_in_camera.z())));
  for (int r = 0; r < image->rows; ++r) {
    const cv::Vec3f* n = posed.normal.ptr<cv::Vec3f>(r);
    const cv::Vec3f* a = posed.albedo.ptr<cv::Vec3f>(r);
    const float* lit = posed.lit.empty() ? nullptr : posed.lit.ptr<float>(r);
    const uint8_t* object = posed.object.empty() ? nullptr : posed.object.ptr<uint8_t>(r);
    const float* frame = posed.frame.empty() ? nullptr : posed.frame.ptr<float>(r);
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
    for (int c = 0; c < image->cols; ++c) {
      if (object && !object[c]) {
        out[c] = surround;
        continue;
      }
      const Vec3 normal = ToEigen(n[c]);
      cv::Vec3f v = a[c] * std::max(0.0f, normal.dot(l));
      if (scene.specular) {
        float s = Highlight(normal, l, half, scene.specular->strength, scene.specular->exponent);
        v += cv::Vec3f(s, s, s);
      }
      if (lit) v *= static_cast<float>(1 - shadow_strength * (1 - lit[c]));
      if (frame) v *= frame[c];  // The rest of the pixel is black, beyond the turned image.
      out[c] = v;
    }
  }
}

// ShadeObject under a near lamp: each pixel lit from the direction toward the lamp from its
// point of the object plane (height 0), turned into the object frame, times the falloff. Cast
// shadows (the lit map) were computed for the direction from the centre point.
void ShadeObjectNearLamp(const Scene& scene, const PosedMaps& posed, const RenderRequest& request,
                         cv::Mat* image) {
  const Eigen::Vector3d& lamp = *request.lamp_px;
  const double shadow_strength = scene.shadows ? scene.shadows->strength : 0;
  const double a = -request.turntable_deg * std::numbers::pi / 180, ca = std::cos(a),
               sa = std::sin(a);
  const cv::Vec3f surround_albedo =
      scene.turntable ? ToCv(scene.turntable->surround_albedo.cast<float>()) : cv::Vec3f(0, 0, 0);
  for (int r = 0; r < image->rows; ++r) {
    const cv::Vec3f* n = posed.normal.ptr<cv::Vec3f>(r);
    const cv::Vec3f* alb = posed.albedo.ptr<cv::Vec3f>(r);
    const float* lit = posed.lit.empty() ? nullptr : posed.lit.ptr<float>(r);
    const uint8_t* object = posed.object.empty() ? nullptr : posed.object.ptr<uint8_t>(r);
    const float* frame = posed.frame.empty() ? nullptr : posed.frame.ptr<float>(r);
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
    for (int c = 0; c < image->cols; ++c) {
      const LampView view = SeeLamp(lamp, PlanePoint(scene, c, r));
      const float falloff = static_cast<float>(view.falloff);
      const Eigen::Vector3d& d = view.direction;  // Camera frame.
      if (object && !object[c]) {                 // The static surround: flat, matte, no shadows.
        out[c] = surround_albedo * static_cast<float>(std::max(0.0, d.z()) * view.falloff);
        continue;
      }
      const Eigen::Vector3d d_object(ca * d.x() - sa * d.y(), sa * d.x() + ca * d.y(), d.z());
      const Vec3 l = d_object.cast<float>(), normal = ToEigen(n[c]);
      cv::Vec3f v = alb[c] * std::max(0.0f, normal.dot(l));
      if (scene.specular) {
        float s = Highlight(normal, l, HalfVector(d_object), scene.specular->strength,
                            scene.specular->exponent);
        v += cv::Vec3f(s, s, s);
      }
      v *= falloff;
      if (lit) v *= static_cast<float>(1 - shadow_strength * (1 - lit[c]));
      if (frame) v *= frame[c];
      out[c] = v;
    }
  }
}

// The sphere's mean colour over pixel (col, row) and the fraction of it the sphere covers.
float SpherePixel(const SphereSpec& s, int col, int row, const Vec3& l, const Vec3& half,
                  Vec3* colour) {
  const Vec3 albedo = s.albedo.cast<float>();
  Vec3 sum = Vec3::Zero();
  int inside = 0;
  for (int i = 0; i < kSphereSamples; ++i) {
    for (int j = 0; j < kSphereSamples; ++j) {
      Eigen::Vector3d nd;
      const double x = col + (j + 0.5) / kSphereSamples - 0.5,
                   y = row + (i + 0.5) / kSphereSamples - 0.5;
      if (!SphereNormal(s, x, y, &nd)) continue;
      const Vec3 n = nd.cast<float>();
      Vec3 v = albedo * std::max(0.0f, n.dot(l));
      v.array() += Highlight(n, l, half, s.strength, s.exponent);
      sum += v;
      ++inside;
    }
  }
  if (inside > 0) *colour = sum / static_cast<float>(inside);
  return static_cast<float>(inside) / (kSphereSamples * kSphereSamples);
}

// Spheres stand in front of the object, fixed in the camera frame (or carried by the turntable,
// `spheres` holding where they are in this image), lit by light_in_camera: all the backdrops
// first, then each ball (glossy or chrome) and its stand, in order.
// Under a near lamp each pixel of a ball is lit from the direction from its point of the ball
// toward the lamp (the ball's centre on the object plane, its surface r n from there), its
// glossy colour times its falloff there: the rays a highlight reflects meet at the lamp, as
// they do in a photograph. A chrome ball shows the lamp's disc along that direction (radiance
// does not fall off with distance).
// With `splats` (a lens blur follows), each chrome lamp's disc is measured apart and listed there
// too, in `image`'s pixels (lens_blur.h). `image` may extend `pad` pixels beyond the frame on
// every side (DrawBackdrops).
void DrawSpheres(const Scene& scene, const std::vector<SphereSpec>& spheres,
                 const RenderRequest& request, cv::Mat* image, std::vector<LampSplat>* splats,
                 int pad) {
  DrawBackdrops(spheres, image, pad);
  const EnvironmentSpec* env = scene.environment ? &*scene.environment : nullptr;
  for (const SphereSpec& s : spheres) {
    const Eigen::Vector3d centre = PlanePoint(scene, s.center_px.x(), s.center_px.y());
    // What the ball's point under pixel (c, r) sees of the lamp (its centre's at the rim).
    auto view_at = [&](int c, int r) {
      Eigen::Vector3d n;
      if (!SphereNormal(s, c, r, &n)) n = Eigen::Vector3d::Zero();
      return SeeLamp(*request.lamp_px, centre + s.radius_px * n);
    };
    const bool chrome = s.material == SphereMaterial::kChrome;
    const int r0 = std::max(-pad, static_cast<int>(std::floor(s.center_px.y() - s.radius_px - 1)));
    const int r1 = std::min(image->rows - 1 - pad,
                            static_cast<int>(std::ceil(s.center_px.y() + s.radius_px + 1)));
    const int c0 = std::max(-pad, static_cast<int>(std::floor(s.center_px.x() - s.radius_px - 1)));
    const int c1 = std::min(image->cols - 1 - pad,
                            static_cast<int>(std::ceil(s.center_px.x() + s.radius_px + 1)));
    for (int r = r0; r <= r1; ++r) {
      cv::Vec3f* out = image->ptr<cv::Vec3f>(r + pad) + pad;
      for (int c = c0; c <= c1; ++c) {
        if (!SphereTouches(s, c, r)) continue;
        Eigen::Vector3d light = request.light_in_camera;
        float falloff = 1;
        if (request.lamp_px) {
          const LampView view = view_at(c, r);
          light = view.direction, falloff = static_cast<float>(view.falloff);
        }
        Vec3 colour;
        if (chrome) {
          LampPart lamp;
          const float cover = ChromePixel(s, env, c, r, light, &colour, splats ? &lamp : nullptr);
          Cover(ToCv(colour), cover, &out[c]);
          if (lamp.value > 0) {
            out[c] += cv::Vec3f(lamp.value, lamp.value, lamp.value);
            lamp.x += pad, lamp.y += pad;
            splats->push_back({r + pad, c + pad, lamp});
          }
          continue;
        }
        // Glossy balls keep the blend they always had (their output is bit-identical to before).
        const float cover = SpherePixel(s, c, r, light.cast<float>(), HalfVector(light), &colour);
        if (cover <= 0) continue;
        if (request.lamp_px) colour *= falloff;
        out[c] += (ToCv(colour) - out[c]) * cover;
      }
    }
    if (s.stand) DrawStand(s, image, pad);
  }
}

// 1 - strength (r / r_corner)^2 about the frame's centre: the corners get 1 - strength. `image`
// may extend `pad` pixels beyond the frame on every side.
void ApplyVignetting(const VignettingSpec& v, cv::Mat* image, int pad = 0) {
  const double cx = (image->cols - 2 * pad - 1) / 2.0 + pad,
               cy = (image->rows - 2 * pad - 1) / 2.0 + pad;
  const double corner2 = (cx - pad) * (cx - pad) + (cy - pad) * (cy - pad);
  if (corner2 <= 0) return;
  for (int r = 0; r < image->rows; ++r) {
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
    const double dy2 = (r - cy) * (r - cy);
    for (int c = 0; c < image->cols; ++c)
      out[c] *= static_cast<float>(1 - v.strength * ((c - cx) * (c - cx) + dy2) / corner2);
  }
}

// Read noise sigma plus shot noise of variance shot * signal, per channel; one deterministic
// stream per row so the result does not depend on threading.
void AddSensorNoise(const SensorNoiseSpec& noise, uint64_t stream, cv::Mat* image) {
  const double var0 = noise.sigma * noise.sigma;
  for (int r = 0; r < image->rows; ++r) {
    GaussianStream gauss(Hash(stream, static_cast<uint64_t>(r)));
    float* out = image->ptr<float>(r);
    for (int i = 0; i < image->cols * 3; ++i) {
      double sd = std::sqrt(var0 + noise.shot * std::max(0.0f, out[i]));
      out[i] += static_cast<float>(sd * gauss.Next());
    }
  }
}

// Per-channel shoulder: linear up to the knee, then 1 - (1 - knee) exp(-(x - knee) / (1 - knee)),
// which has slope 1 at the knee and tends to 1 (C1, never reaches it).
double Shoulder(double x, double knee) {
  if (x <= knee) return x;
  double span = 1 - knee;
  return 1 - span * std::exp(-(x - knee) / span);
}

// Figure 4 of the report: bright colours curve toward white instead of clipping along a ray.
// Each channel goes through the shoulder; then the colour is mixed toward grey at the level of
// its brightest channel, by desaturation * (1 - exp(-(max - knee) / (1 - knee))), which is 0 up
// to the knee. As exposure rises the mix -> desaturation and the level -> 1: white.
void ApplyResponse(const ResponseSpec& response, cv::Mat* image) {
  const double span = 1 - response.knee;
  for (int r = 0; r < image->rows; ++r) {
    cv::Vec3f* out = image->ptr<cv::Vec3f>(r);
    for (int c = 0; c < image->cols; ++c) {
      const cv::Vec3f x = out[c];
      const double peak = std::max({x[0], x[1], x[2]});
      const double level = Shoulder(peak, response.knee);
      const double mix =
          response.desaturation * (1 - std::exp(-std::max(0.0, peak - response.knee) / span));
      for (int k = 0; k < 3; ++k) {
        double y = Shoulder(x[k], response.knee);
        y += mix * (level - y);
        if (response.gamma != 1 && y > 0) y = std::pow(y, response.gamma);
        out[c][k] = static_cast<float>(y);
      }
    }
  }
}
}  // namespace

bool SphereNormal(const SphereSpec& sphere, double x, double y, Eigen::Vector3d* normal) {
  const double dx = (x - sphere.center_px.x()) / sphere.radius_px;
  const double dy = -(y - sphere.center_px.y()) / sphere.radius_px;  // y up.
  const double rho2 = dx * dx + dy * dy;
  if (rho2 >= 1) return false;
  *normal = Eigen::Vector3d(dx, dy, std::sqrt(1 - rho2));
  return true;
}

bool SphereTouches(const SphereSpec& sphere, int col, int row) {
  return std::hypot(col - sphere.center_px.x(), row - sphere.center_px.y()) <
         sphere.radius_px + 0.75;
}

namespace {
// "frame": "whole": every camera pixel turns. The part of a pixel inside the image is ramped over
// one pixel across the image's edge (as the albedo regions' edges are): 0.5 + the object point's
// distance inside the edge, so at the reference pose every pixel is whole (its centre is half a
// pixel in) and one seeing a point beyond the edge is black.
void PoseWholeFrame(const TurntableSpec& t, const ObjectMaps& maps, double turntable_deg,
                    const cv::Mat& lit_in_object, PosedMaps* posed) {
  PosedMaps& p = *posed;
  const int rows = maps.normal.rows, cols = maps.normal.cols;
  p.frame.create(rows, cols, CV_32F);
  const double a = -turntable_deg * std::numbers::pi / 180, ca = std::cos(a), sa = std::sin(a);
  const double cx = t.center_px.x(), cy = t.center_px.y();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double dx = c - cx, dy = cy - r;  // y up.
      const double x = cx + ca * dx - sa * dy, y = cy - (sa * dx + ca * dy);
      const double inside = std::min({x + 0.5, cols - 0.5 - x, y + 0.5, rows - 0.5 - y});
      const float cover = static_cast<float>(std::clamp(0.5 + inside, 0.0, 1.0));
      p.frame.at<float>(r, c) = cover;
      p.object.at<uint8_t>(r, c) = cover > 0;
      if (cover <= 0) {
        p.normal.at<cv::Vec3f>(r, c) = cv::Vec3f(0, 0, 1);
        p.albedo.at<cv::Vec3f>(r, c) = cv::Vec3f(0, 0, 0);
        if (!p.lit.empty()) p.lit.at<float>(r, c) = 1;
        continue;
      }
      const Bilinear b(x, y, cols, rows);
      p.normal.at<cv::Vec3f>(r, c) = cv::normalize(b.Sample<cv::Vec3f>(maps.normal));
      p.albedo.at<cv::Vec3f>(r, c) = b.Sample<cv::Vec3f>(maps.albedo);
      if (!p.lit.empty()) p.lit.at<float>(r, c) = b.Sample<float>(lit_in_object);
    }
  }
}
}  // namespace

void PoseObject(const Scene& scene, const ObjectMaps& maps, double turntable_deg,
                const cv::Mat& lit_in_object, PosedMaps* posed) {
  PosedMaps& p = *posed;
  if (!scene.turntable) {
    p.normal = maps.normal, p.albedo = maps.albedo, p.lit = lit_in_object;
    return;
  }
  const TurntableSpec& t = *scene.turntable;
  const int rows = maps.normal.rows, cols = maps.normal.cols;
  p.normal.create(rows, cols, CV_32FC3);
  p.albedo.create(rows, cols, CV_32FC3);
  p.object.create(rows, cols, CV_8U);
  if (lit_in_object.empty())
    p.lit.release();
  else
    p.lit.create(rows, cols, CV_32F);
  if (t.frame == TurntableSpec::Frame::kWhole) {
    PoseWholeFrame(t, maps, turntable_deg, lit_in_object, posed);
    return;
  }
  const double a = -turntable_deg * std::numbers::pi / 180, ca = std::cos(a), sa = std::sin(a);
  const double cx = t.center_px.x(), cy = t.center_px.y(),
               r2 = t.surround_radius_px * t.surround_radius_px;
  const cv::Vec3f surround = ToCv(t.surround_albedo.cast<float>());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double dx = c - cx, dy = cy - r;  // y up.
      const bool inside = dx * dx + dy * dy <= r2;
      p.object.at<uint8_t>(r, c) = inside;
      if (!inside) {
        p.normal.at<cv::Vec3f>(r, c) = cv::Vec3f(0, 0, 1);
        p.albedo.at<cv::Vec3f>(r, c) = surround;
        if (!p.lit.empty()) p.lit.at<float>(r, c) = 1;
        continue;
      }
      // Object point seen here: R(-angle) (p - centre) + centre, back in (column, row).
      const Bilinear b(cx + ca * dx - sa * dy, cy - (sa * dx + ca * dy), cols, rows);
      p.normal.at<cv::Vec3f>(r, c) = cv::normalize(b.Sample<cv::Vec3f>(maps.normal));
      p.albedo.at<cv::Vec3f>(r, c) = b.Sample<cv::Vec3f>(maps.albedo);
      if (!p.lit.empty()) p.lit.at<float>(r, c) = b.Sample<float>(lit_in_object);
    }
  }
}

Eigen::Vector2d TurnedPoint(const TurntableSpec& turntable, const Eigen::Vector2d& q,
                            double turntable_deg) {
  if (turntable_deg == 0) return q;
  const double a = turntable_deg * std::numbers::pi / 180, ca = std::cos(a), sa = std::sin(a);
  const Eigen::Vector2d& c = turntable.center_px;
  const double dx = q.x() - c.x(), dy = c.y() - q.y();  // y up.
  return {c.x() + ca * dx - sa * dy, c.y() - (sa * dx + ca * dy)};
}

std::vector<SphereSpec> SpheresAt(const Scene& scene, double turntable_deg) {
  std::vector<SphereSpec> spheres = scene.spheres;
  for (SphereSpec& s : spheres)
    if (s.on_table) s.center_px = TurnedPoint(*scene.turntable, s.center_px, turntable_deg);
  return spheres;
}

// The passes from the spheres to the lens blur, under a blur (lens_blur.h), on buffers->image
// (the shaded object). A lens sees beyond the frame: the spheres are drawn on a canvas `pad`
// pixels wider on every side (the blur's reach), whose margin is otherwise the frame reflected
// (the object's extension the blur assumed before); so a ball cut by the border blurs into the
// frame as itself. The margin's spheres get the flash, vignetting and exposure, not the flare
// (computed in the frame, as without a blur). The lamps' discs are spread exactly.
void BlurredPasses(const Scene& scene, const RenderRequest& request, RenderBuffers* buffers) {
  const int pad = BlurReachPx(*scene.blur);
  cv::Mat& image = buffers->image;
  cv::Mat& canvas = buffers->canvas;
  cv::copyMakeBorder(image, canvas, pad, pad, pad, pad, cv::BORDER_REFLECT);
  const cv::Rect frame(pad, pad, image.cols, image.rows);
  std::vector<SphereSpec> spheres = SpheresAt(scene, request.turntable_deg);
  std::vector<LampSplat>& splats = buffers->splats;
  splats.clear();
  if (!spheres.empty()) DrawSpheres(scene, spheres, request, &canvas, &splats, pad);
  cv::Mat* gains = splats.empty() ? nullptr : &buffers->splat_gains;
  if (gains) SplatGains(splats, canvas.size(), gains);
  if (request.power != 1) {  // The flash: object, spheres and room alike.
    canvas *= request.power;
    if (gains) *gains *= request.power;
  }
  if (scene.vignetting) {
    ApplyVignetting(*scene.vignetting, &canvas, pad);
    if (gains) ApplyVignetting(*scene.vignetting, gains, pad);
  }
  if (scene.exposure) {
    canvas *= scene.exposure->gain;
    if (gains) *gains *= scene.exposure->gain;
  }
  cv::Mat inner = canvas(frame);
  if (scene.flare) ApplyFlare(*scene.flare, &inner);
  // The margin: the frame reflected, except where a sphere, its backdrop or its stand lies.
  cv::Mat& margin = buffers->margin;
  cv::copyMakeBorder(inner, margin, pad, pad, pad, pad, cv::BORDER_REFLECT);
  for (int r = 0; r < canvas.rows; ++r) {
    const bool inside_rows = r >= pad && r < pad + image.rows;
    for (int c = 0; c < canvas.cols; ++c) {
      if (inside_rows && c == pad) c = pad + image.cols;  // The frame is the canvas already.
      if (c >= canvas.cols) break;
      bool sphere = false;
      for (const SphereSpec& s : spheres)
        sphere = sphere || SphereTouches(s, c - pad, r - pad) ||
                 BackdropOrStandTouches(s, c - pad, r - pad);
      if (!sphere) canvas.at<cv::Vec3f>(r, c) = margin.at<cv::Vec3f>(r, c);
    }
  }
  ApplyLensBlur(*scene.blur, splats, buffers->splat_gains, &canvas);
  canvas(frame).copyTo(image);
}

const cv::Mat& RenderImage(const Scene& scene, const ObjectMaps& maps, const RenderRequest& request,
                           RenderBuffers* buffers) {
  cv::Mat lit;
  if (scene.shadows) {
    ComputeLitMap(maps.height, maps.height_t, request.light_in_object, &buffers->lit,
                  &buffers->lit_scratch);
    lit = buffers->lit;
  }
  PoseObject(scene, maps, request.turntable_deg, lit, &buffers->posed);
  cv::Mat& image = buffers->image;
  image.create(maps.normal.size(), CV_32FC3);
  if (request.lamp_px)
    ShadeObjectNearLamp(scene, buffers->posed, request, &image);
  else
    ShadeObject(scene, buffers->posed, request, &image);
  if (scene.blur) {
    BlurredPasses(scene, request, buffers);
  } else {
    if (!scene.spheres.empty())
      DrawSpheres(scene, SpheresAt(scene, request.turntable_deg), request, &image, nullptr, 0);
    if (request.power != 1) image *= request.power;  // The flash: object, spheres and room alike.
    if (scene.vignetting) ApplyVignetting(*scene.vignetting, &image);
    if (scene.exposure) image *= scene.exposure->gain;
    // Lens flare spreads what will clip, so it follows the gain; the sensor's noise comes after.
    if (scene.flare) ApplyFlare(*scene.flare, &image);
  }
  if (scene.noise && request.noise_stream)
    AddSensorNoise(*scene.noise, *request.noise_stream, &image);
  if (scene.response) ApplyResponse(*scene.response, &image);
  // Per-channel clipping at full scale: a channel that saturates stops while the others go on.
  if (scene.exposure) {
    cv::max(image, 0.0, image);
    cv::min(image, 1.0, image);
  }
  return image;
}

const cv::Mat& ToFilePixels(const cv::Mat& rgb, const OutputSpec& output, OutputFormat format,
                            RenderBuffers* buffers) {
  cv::cvtColor(rgb, buffers->bgr, cv::COLOR_RGB2BGR);
  if (format == OutputFormat::kExr) return buffers->bgr;
  if (output.encoding == OutputEncoding::kSrgb) {
    // The camera's encoding of its linear signal (what clips stays at full scale).
    cv::Mat flat = buffers->bgr.reshape(1);
    flat.forEach<float>([](float& v, const int*) { v = LinearToSrgb(std::clamp(v, 0.0f, 1.0f)); });
  }
  const bool sixteen = format == OutputFormat::kPng16;
  // convertTo rounds to nearest and saturates to [0, full scale].
  buffers->bgr.convertTo(buffers->pixels, sixteen ? CV_16UC3 : CV_8UC3, sixteen ? 65535.0 : 255.0);
  return buffers->pixels;
}

}  // namespace ptm::sim
