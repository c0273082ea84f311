// Rendering one simulated photograph: each pass runs only when the scene names its effect.
// Order: pose (turntable) -> Lambert (+ specular) x shadows (x near-lamp falloff) -> spheres ->
// flash power -> vignetting -> exposure gain -> flare -> lens blur (lens_blur.h) -> sensor
// noise -> camera response -> clipping -> encoding and quantisation (ToFilePixels).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "capture/sim/lens_blur.h"
#include "capture/sim/scene.h"
#include "capture/sim/surface.h"

namespace ptm::sim {

struct RenderRequest {
  Eigen::Vector3d light_in_camera{0, 0, 1};  // Lights the spheres and the static surround.
  Eigen::Vector3d light_in_object{0, 0, 1};  // Lights the object (turntable undone).
  double turntable_deg = 0;                  // Object rotation, CCW with y up; 0 = reference pose.
  std::optional<uint64_t> noise_stream;      // Sensor noise stream; none for noise-free truth.
  // A near lamp's position (lamp.h: relative to the object-plane centre, camera frame, pixels);
  // none: the distant light_in_camera / light_in_object.
  std::optional<Eigen::Vector3d> lamp_px;
  double power = 1;  // Flash power: multiplies the whole signal before vignetting and noise.
};

// What the camera sees of the object at a turntable angle, per camera pixel.
struct PosedMaps {
  cv::Mat normal;  // CV_32FC3, object-frame normal of the surface point seen there.
  cv::Mat albedo;  // CV_32FC3.
  cv::Mat lit;     // CV_32F lit fraction; empty when the scene has no shadows.
  cv::Mat object;  // CV_8U, 1 on the turning object, 0 on the static surround; empty: all object.
  cv::Mat frame;   // CV_32F, the fraction of the pixel inside the turned image ("frame": "whole"
                   // only; empty otherwise): the rest is black.
};

// Scratch images kept from one render to the next by one thread: fresh multi-megabyte buffers
// per image would cost more in page faults than the shading itself.
struct RenderBuffers {
  cv::Mat image;             // The render (what RenderImage returns).
  cv::Mat lit, lit_scratch;  // Shadows in the object frame.
  PosedMaps posed;           // Turntable scenes only.
  cv::Mat bgr, pixels;       // ToFilePixels.
  // Under a lens blur (lens_blur.h): the frame and the blur's reach beyond it, the frame
  // reflected, the chrome lamps' discs and what the passes before the blur made of their pixels.
  cv::Mat canvas, margin;
  std::vector<LampSplat> splats;
  cv::Mat splat_gains;
};

// Linear RGB (CV_32FC3, channel 0 red, 1 = full scale) after every named pass, before
// quantisation, in buffers->image. Single-threaded: the caller runs images in parallel.
const cv::Mat& RenderImage(const Scene& scene, const ObjectMaps& maps, const RenderRequest& request,
                           RenderBuffers* buffers);

// Poses the object maps (and the lit map computed in the object frame, may be empty) at
// `turntable_deg`: the camera pixel p sees object point R(-angle) (p - centre) + centre, sampled
// bilinearly, into `posed` (its buffers are reused). Without a turntable the maps are shared,
// not copied. With "frame": "whole" every pixel turns and those whose object point lies beyond
// the image's edges (by more than the 1-px soft edge) are off the object: albedo 0.
void PoseObject(const Scene& scene, const ObjectMaps& maps, double turntable_deg,
                const cv::Mat& lit_in_object, PosedMaps* posed);

// Where the object point q (pixels, reference pose) appears at `turntable_deg`:
// R(angle) (q - centre) + centre, as (column, row). Exactly q at angle 0.
Eigen::Vector2d TurnedPoint(const TurntableSpec& turntable, const Eigen::Vector2d& q,
                            double turntable_deg);

// The scene's spheres as drawn at `turntable_deg`: those "on_table" with their centres turned
// (TurnedPoint), the others as they are.
std::vector<SphereSpec> SpheresAt(const Scene& scene, double turntable_deg);

// The sphere's camera-frame normal at image point (x, y) (pixels, may be fractional); false
// where the point is off the sphere.
bool SphereNormal(const SphereSpec& sphere, double x, double y, Eigen::Vector3d* normal);

// Whether any of pixel (col, row) may show the sphere (its centre within radius + 0.75 px, which
// holds the pixel's corners): such pixels are not pure object surface.
bool SphereTouches(const SphereSpec& sphere, int col, int row);

// The file's pixels: BGR; 8- and 16-bit rounded to nearest and clamped to [0, full scale], float
// unchanged (EXR). Uses buffers->bgr and buffers->pixels; returns one of them.
// `output.encoding` sRGB encodes 8- and 16-bit values first; `format` may differ from
// output.format (held-out truth of a JPEG scene is PNG).
const cv::Mat& ToFilePixels(const cv::Mat& rgb, const OutputSpec& output, OutputFormat format,
                            RenderBuffers* buffers);

}  // namespace ptm::sim
