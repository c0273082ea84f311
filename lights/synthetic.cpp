#include "lights/synthetic.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "capture/base/atomic_file.h"
#include "capture/manifest.h"
#include "lights/sphere_model.h"

namespace ptm::lights {
namespace {

CameraModel Camera(const SyntheticScene& s) {
  CameraModel c;
  c.focal_px = s.focal_px;
  c.principal_px = Eigen::Vector2d((s.width - 1) / 2.0, (s.height - 1) / 2.0);
  return c;
}

Eigen::Vector3d LightAt(const SyntheticLight& l, const Eigen::Vector3d& point) {
  return l.position ? (*l.position - point).normalized() : l.direction.normalized();
}

// Radiance of one sub-sample at (x, y).
double Shade(const SyntheticScene& scene, const CameraModel& cam,
             const std::vector<SyntheticLight>& lights, double x, double y) {
  double value = 0;
  bool on_sphere = false;
  for (const SyntheticSphere& s : scene.spheres) {
    const Eigen::Vector3d geom(s.center_px.x(), s.center_px.y(), s.radius_px);
    Eigen::Vector3d n, v;
    if (!SurfaceAt<double>(cam, geom.data(), x, y, &n, &v)) continue;
    const Eigen::Vector3d p = SurfacePoint3d(cam, geom, n);
    for (const SyntheticLight& light : lights) {
      const Eigen::Vector3d l = LightAt(light, p);
      const double nl = n.dot(l);
      if (nl <= 0) continue;
      const double nh = std::max(0.0, n.dot((l + v).normalized()));
      value += light.intensity * (s.albedo * nl + s.strength * std::pow(nh, s.exponent));
    }
    on_sphere = true;
    break;
  }
  if (!on_sphere) {
    const Eigen::Vector3d p(x - cam.principal_px.x(), -(y - cam.principal_px.y()), 0);
    const double albedo =
        scene.background * (1 + scene.texture * std::sin(x / 5.3) * std::cos(y / 7.1));
    for (const SyntheticLight& light : lights)
      value += light.intensity * albedo * std::max(0.0, LightAt(light, p).z());
  }
  if (scene.shadow.head<2>().norm() > 0 &&
      scene.shadow.x() * x + scene.shadow.y() * y + scene.shadow.z() > 0)
    value *= scene.shadow_factor;
  return value;
}

bool NearSphere(const SyntheticScene& scene, int c, int r) {
  for (const SyntheticSphere& s : scene.spheres)
    if (std::hypot(c - s.center_px.x(), r - s.center_px.y()) < s.radius_px * 1.2 + 2) return true;
  return false;
}

}  // namespace

cv::Mat RenderSynthetic(const SyntheticScene& scene, const std::vector<SyntheticLight>& lights,
                        const std::vector<SyntheticBlob>& blobs) {
  const CameraModel cam = Camera(scene);
  cv::Mat grey(scene.height, scene.width, CV_32F);
  cv::parallel_for_(cv::Range(0, scene.height), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      for (int c = 0; c < scene.width; ++c) {
        const int n = NearSphere(scene, c, r) ? scene.supersample : 1;
        double sum = 0, cover = 0;
        double blob_value = 0;
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) {
            const double x = c + (j + 0.5) / n - 0.5, y = r + (i + 0.5) / n - 0.5;
            bool in_blob = false;
            for (const SyntheticBlob& b : blobs)
              if (std::hypot(x - b.center_px.x(), y - b.center_px.y()) < b.radius_px)
                in_blob = true, blob_value = b.value;
            if (in_blob)
              cover += 1;
            else
              sum += Shade(scene, cam, lights, x, y);
          }
        }
        grey.at<float>(r, c) = static_cast<float>((sum + cover * blob_value) / (n * n));
      }
    }
  });
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>{grey, grey, grey}, out);
  return out;
}

cv::Mat QuantiseTo8Bit(const cv::Mat& linear, double noise_sigma, unsigned seed) {
  cv::Mat noisy = linear.clone();
  if (noise_sigma > 0) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> gauss(0, static_cast<float>(noise_sigma));
    for (auto it = noisy.begin<float>(); it != noisy.end<float>(); ++it) *it += gauss(rng);
  }
  cv::Mat out;
  noisy.convertTo(out, CV_8U, 255.0);  // Rounds to nearest and saturates.
  return out;
}

std::filesystem::path WriteSyntheticCapture(const std::filesystem::path& dir,
                                            const SyntheticScene& scene,
                                            const std::vector<std::vector<SyntheticLight>>& lights,
                                            const std::vector<std::vector<SyntheticBlob>>& blobs,
                                            bool hints, double noise_sigma) {
  EnsureDirectory(dir / "images");
  Capture capture;
  for (size_t i = 0; i < lights.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "img_%03zu.png", i);
    const cv::Mat linear = RenderSynthetic(
        scene, lights[i], i < blobs.size() ? blobs[i] : std::vector<SyntheticBlob>{});
    WriteImageAtomic(dir / "images" / name,
                     QuantiseTo8Bit(linear, noise_sigma, static_cast<unsigned>(i + 1)));
    CaptureImage im;
    im.path = std::filesystem::absolute(dir / "images" / name);
    capture.images.push_back(im);
  }
  if (hints)
    for (const SyntheticSphere& s : scene.spheres)
      capture.spheres.push_back({s.center_px, s.radius_px});
  if (scene.focal_px > 0) capture.focal_length_px = scene.focal_px;
  capture.notes = "synthetic spheres (ptm::lights::WriteSyntheticCapture)";
  capture.encoding = Encoding::Linear("stated: the synthetic spheres are rendered in linear light");
  WriteCapture(dir / "capture.json", capture);
  return dir / "capture.json";
}

}  // namespace ptm::lights
