// Synthetic glossy spheres for the tests and benchmarks of the lights stage: the cases the
// simulator does not render (perspective, near lights, two lamps at once, cast shadows on the
// sphere, bright blobs that are not the highlight). Same shading as the simulator's spheres:
// albedo (n . l) plus a Blinn-Phong lobe strength (n . h)^exponent, h = normalize(l + v),
// supersampled; the background is a flat, textured Lambertian plane at z = 0.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace ptm::lights {

struct SyntheticSphere {
  Eigen::Vector2d center_px{80, 60};  // Image of the centre (sphere_model.h), pixels.
  double radius_px = 30;              // Image radius.
  double albedo = 0.02;
  double strength = 1;    // Lobe height.
  double exponent = 500;  // Lobe sharpness.
};

struct SyntheticLight {
  Eigen::Vector3d direction{0, 0, 1};       // A distant light, camera frame (normalised).
  std::optional<Eigen::Vector3d> position;  // Or a point light (orthographic only), in the
                                            // frame of SurfacePoint3d: pixels, origin at the
                                            // image centre on the plane z = 0.
  double intensity = 1;
};

// A flat disc painted over the rendering (a label, a window's reflection); value > 1 saturates.
struct SyntheticBlob {
  Eigen::Vector2d center_px{0, 0};
  double radius_px = 5;
  double value = 2;
};

struct SyntheticScene {
  int width = 160, height = 120;
  double focal_px = 0;  // Perspective when positive (principal point at the centre).
  std::vector<SyntheticSphere> spheres;
  double background = 0.5;          // Albedo of the background plane.
  double texture = 0.3;             // Relative amplitude of its pattern.
  Eigen::Vector3d shadow{0, 0, 0};  // Pixels with a x + b y + c > 0 are in shadow; 0: none.
  double shadow_factor = 0.05;      // Light left in the shadow.
  int supersample = 4;              // Sub-samples per pixel side near the spheres.
};

// One image lit by the sum of `lights`, linear, CV_32FC3 (grey), blobs painted over.
cv::Mat RenderSynthetic(const SyntheticScene& scene, const std::vector<SyntheticLight>& lights,
                        const std::vector<SyntheticBlob>& blobs = {});

// Rounds to 8 bits, saturating, after adding Gaussian noise of `noise_sigma` (full scale 1).
cv::Mat QuantiseTo8Bit(const cv::Mat& linear, double noise_sigma = 0, unsigned seed = 1);

// Renders one image per entry of `lights` (blobs[i] painted on image i when given) as 8-bit
// PNGs in dir/images and writes dir/capture.json (manual, no lights; sphere hints when
// `hints`; focal_length_px when perspective). Returns the manifest's path.
std::filesystem::path WriteSyntheticCapture(
    const std::filesystem::path& dir, const SyntheticScene& scene,
    const std::vector<std::vector<SyntheticLight>>& lights,
    const std::vector<std::vector<SyntheticBlob>>& blobs = {}, bool hints = false,
    double noise_sigma = 0);

}  // namespace ptm::lights
