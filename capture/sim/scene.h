// The simulator's scene, as read from SCENE.json (docs/simulator.md lists every key). Internal
// to the capture library; the public entry point is capture/simulate.h.
//
// Coordinates: positions are in pixels, x = column, y = row (rows grow downward), the centre of
// the top-left pixel at (0, 0). Directions (lights, normals, slopes) are in the .lp frame: x right,
// y UP the image, z toward the camera. Colours are linear RGB, 1 = full scale.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ptm::sim {

inline constexpr int kSceneFormatVersion = 1;

// Smooth fractal value noise (sim_random.h).
struct NoiseSpec {
  double amplitude = 0;  // Peak deviation (pixels of height, or albedo units).
  double scale_px = 8;   // Feature size of the coarsest octave.
  int octaves = 3;       // Octaves summed, each half the size and amplitude of the last.
};

struct Feature {
  enum class Type { kBump, kRidge, kPlane, kGrating };
  Type type = Type::kBump;
  Eigen::Vector2d center_px{0, 0};         // Bump centre.
  std::vector<Eigen::Vector2d> points_px;  // Ridge / groove polyline (two or more points).
  double sigma_px = 1;                     // Gaussian width (bump radius, ridge cross-section).
  double height_px = 0;                    // Peak height; negative for grooves.
  Eigen::Vector2d slope{0, 0};             // Plane: dh/dx, dh/dy with y UP (pixels per pixel).
  double period_px = 0;                    // Grating: wavelength along its direction.
  double angle_deg = 0;                    // Grating: direction of the wave, CCW from +x (y up).
  double phase_deg = 0;                    // Grating: phase at the image centre.
};

struct SurfaceSpec {
  double height_scale = 1;           // Multiplies every feature and the texture.
  std::vector<Feature> features;     // Summed.
  std::optional<NoiseSpec> texture;  // Fine relief added on top.
};

struct Region {
  enum class Shape { kDisc, kRect, kChecker };
  Shape shape = Shape::kDisc;
  Eigen::Vector2d center_px{0, 0};             // Disc.
  double radius_px = 0;                        // Disc.
  Eigen::Vector2d min_px{0, 0}, max_px{0, 0};  // Rectangle corners; checker bounds when bounded.
  Eigen::Vector3d color{0, 0, 0};              // Checker: the cell at the grid's origin.
  bool bounded = false;                        // Checker: inside min_px..max_px only (else all).
  double cell_px = 0;                          // Checker: side of a square cell.
  double angle_deg = 0;                        // Checker: grid rotation, CCW (y up).
  Eigen::Vector3d color2{0, 0, 0};             // Checker: the other cells.
};

struct AlbedoSpec {
  Eigen::Vector3d color{0.7, 0.7, 0.7};  // Base colour.
  std::vector<Region> regions;           // Painted over the base in order, 1-pixel soft edges.
  std::optional<NoiseSpec> noise;        // Per-channel smooth variation added last.
};

struct Ring {
  double elevation_deg = 45;
  int count = 8;
  double azimuth_offset_deg = 0;
};

struct LightSpec {
  enum class Type { kSpiral, kRings, kArc, kList };
  Type type = Type::kSpiral;
  int count = 0;                                          // Spiral, arc.
  double min_elevation_deg = 15, max_elevation_deg = 75;  // Spiral, arc.
  double azimuth_offset_deg = 0;                          // Spiral: rotates the whole set.
  double azimuth_deg = 0;                   // Arc: the vertical plane the lamp moves in.
  std::vector<Ring> rings;                  // Rings.
  std::vector<Eigen::Vector3d> directions;  // List (normalised).
  int Count() const;
};

struct ShadowSpec {
  double strength = 1;  // 1: no direct light in shadow; 0.5: half of it remains.
};

struct SpecularSpec {
  double strength = 0.3;  // Peak of the white Blinn-Phong lobe.
  double exponent = 30;
};

// A dark disc painted about a sphere before any ball (a black velvet backdrop), optionally with
// a table edge: rows below table_y_px take table_color. The same in every image.
struct BackdropSpec {
  double radius_px = 0;                        // Default: 1.5 x the sphere's radius.
  Eigen::Vector3d color{0.004, 0.004, 0.004};  // About one 8-bit level: nearly black.
  std::optional<double> table_y_px;            // The edge's row; none: no table.
  Eigen::Vector3d table_color{0.03, 0.03, 0.03};
};

// A post holding the ball, drawn over its lower rim: from top_px below the centre downward.
struct StandSpec {
  double width_px = 0;                      // Default: a third of the sphere's radius.
  double top_px = 0;                        // Default: 0.8 x the radius (it hides the lower rim).
  double length_px = 0;                     // 0: down to the bottom of the image.
  Eigen::Vector3d color{0.02, 0.02, 0.02};  // Matte, unlit: the same in every image.
};

enum class SphereMaterial { kGlossy, kChrome };

struct SphereSpec {
  Eigen::Vector2d center_px{0, 0};
  double radius_px = 30;
  SphereMaterial material = SphereMaterial::kGlossy;
  Eigen::Vector3d albedo{0.02, 0.02, 0.02};  // Glossy: diffuse part, mostly dark.
  double strength = 1;                       // Glossy: specular peak.
  double exponent = 500;     // Glossy: sharp, a highlight of a few pixels at the mirror direction.
  double reflectance = 0.8;  // Chrome: fraction of the environment it reflects.
  double lamp_radius_deg = 2;  // Chrome: angular radius of the lamp's disc.
  double lamp_radiance = 10;   // Chrome: as seen in the ball; far above full scale, so it clips.
  std::optional<BackdropSpec> backdrop;
  std::optional<StandSpec> stand;
  bool hint = true;       // Written into capture.json as a sphere hint (always in the truth).
  bool on_table = false;  // Rides on the turntable: its centre turns with the object.
};

// A bright rectangle of the room (a window or softbox) that chrome balls reflect: everything
// along directions within width_deg x height_deg of `direction` (.lp frame, unit).
struct WindowSpec {
  Eigen::Vector3d direction{0, 0, 1};
  double width_deg = 20, height_deg = 15;
  Eigen::Vector3d radiance{1.5, 1.5, 1.5};  // Above full scale after reflectance: it clips.
};

// The floor or table the ball stands on: directions below elevation_deg (y < sin(elevation)).
struct FloorSpec {
  double elevation_deg = -10;
  Eigen::Vector3d color{0.06, 0.06, 0.06};  // Brighter than the room.
};

// What chrome spheres reflect besides the lamp; the same in every image.
struct EnvironmentSpec {
  Eigen::Vector3d room_color{0.02, 0.02, 0.02};  // Radiance of the room at the horizon.
  double room_gradient = 0.5;       // room_color (1 + gradient r_y): brighter toward the ceiling.
  std::vector<WindowSpec> windows;  // Over the room and the floor, first one wins.
  std::optional<FloorSpec> floor;
};

// Bloom and streaks around pixels that will clip (render.cpp applies it after the exposure gain).
struct FlareSpec {
  double threshold = 1;          // Linear signal above which a channel's excess spreads.
  double bloom_radius_px = 4;    // Gaussian sigma of the halo.
  double bloom_strength = 0.05;  // Fraction of the excess spread into the halo.
  int star_points = 6;           // Number of streaks (rays from the source).
  double star_length_px = 40;    // Length of each streak.
  double star_strength = 0.05;   // Fraction of the excess spread into all the streaks together.
  double star_angle_deg = 15;    // Direction of the first streak, CCW from +x (y up).
};

struct TurntableSpec {
  enum class Frame { kDisc, kWhole };
  Eigen::Vector2d center_px{0, 0};
  std::vector<double> angles_deg;  // One per image, CCW (y up); the first is 0.
  Frame frame = Frame::kDisc;      // kWhole: the whole image turns; black beyond its edges.
  double surround_radius_px = 0;   // The turning disc; outside it the static surround (kDisc).
  Eigen::Vector3d surround_albedo{0.03, 0.03, 0.03};  // kWhole: 0 (black beyond the frame).
};

// A lamp at a finite distance: image i's lamp sits at C + distance_px * l_i (C the object-plane
// centre point: the image centre at height 0; l_i that image's light direction, camera frame).
// Each point sees its own direction toward the lamp and the falloff (distance_px / |P - X|)^2.
struct NearLampSpec {
  double distance_px = 800;  // From C to the lamp, in pixels.
};

// A flash whose power varies from image to image: image i's whole signal is multiplied by
// p_i, lognormal with mean 1, drawn from the scene seed and i alone.
struct FlashSpec {
  double power_sigma = 0.1;  // Relative standard deviation of p_i (std(p) / mean(p)).
};

struct SensorNoiseSpec {
  double sigma = 0.01;  // Gaussian read noise, in full-scale units.
  double shot = 0;      // Shot noise: variance shot * value (value in full-scale units).
};

struct ExposureSpec {
  double gain = 1;  // Multiplies the linear signal; each channel then clips at full scale.
};

struct ResponseSpec {
  double knee = 0.5;        // Linear below; a smooth shoulder toward 1 above.
  double desaturation = 1;  // How far bright colours are pulled toward white (0..1).
  double gamma = 1;         // Output exponent applied last (1: linear).
};

struct VignettingSpec {
  double strength = 0.3;  // Attenuation at the image corners: 1 - strength (r/r_corner)^2.
};

// The lens' point spread (render.cpp applies it after the flare, before the sensor's noise): a
// Gaussian of this sigma, which no real lens beats (diffraction and aberrations, defocus,
// the demosaicing's interpolation all soften an edge over a pixel or two).
struct BlurSpec {
  double sigma_px = 0.8;
};

enum class OutputFormat { kPng8, kPng16, kJpeg, kExr };

// How the written code values encode the simulated (linear) light: as is, or through the sRGB
// curve, as a camera writes its JPEGs (the response's shoulder, when named, comes before it).
enum class OutputEncoding { kLinear, kSrgb };

struct OutputSpec {
  OutputFormat format = OutputFormat::kPng8;
  int jpeg_quality = 95;
  OutputEncoding encoding = OutputEncoding::kLinear;  // 8/16-bit files only; EXR is linear.
  std::string Extension() const;  // ".png", ".jpg", ".exr" for the photographs.
};

struct Scene {
  std::string source;  // The scene file, for messages.
  int width = 0, height = 0;
  uint64_t seed = 1;
  SurfaceSpec surface;
  AlbedoSpec albedo;
  LightSpec lights;
  std::optional<LightSpec> heldout_lights;
  std::optional<ShadowSpec> shadows;
  std::optional<SpecularSpec> specular;
  std::vector<SphereSpec> spheres;
  std::optional<EnvironmentSpec> environment;  // Reflected by chrome spheres.
  std::optional<TurntableSpec> turntable;
  std::optional<NearLampSpec> near_lamp;  // Capture images only; held-out lights stay distant.
  std::optional<FlashSpec> flash;         // Capture images only; held-out power stays 1.
  std::optional<SensorNoiseSpec> noise;
  std::optional<ExposureSpec> exposure;
  std::optional<ResponseSpec> response;
  std::optional<VignettingSpec> vignetting;
  std::optional<FlareSpec> flare;
  std::optional<BlurSpec> blur;
  OutputSpec output;

  // The passes that run, comma-separated, ending with the output format ("lambert,shadows,png8").
  std::string Effects() const;
};

// Parses and validates the text of a scene file; `source` names it in messages. Throws InputError
// naming it for bad JSON, a wrong "format" or "format_version", unknown keys (named with their
// place) and out-of-range values.
Scene ParseScene(const std::string& text, const std::string& source);

}  // namespace ptm::sim
