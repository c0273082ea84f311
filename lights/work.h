// Internal to the lights library: what FindLights keeps per sphere between its steps, and the
// steps after the closed-form highlights (solve.cpp).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "lights/highlight.h"
#include "lights/lights.h"
#include "lights/outline.h"
#include "lights/rim_model.h"
#include "lights/sphere_model.h"

namespace ptm::lights {

// How the crops' values relate to the files (linear light, full scale 1).
struct Photometry {
  double saturation = HUGE_VAL;  // Level at or above which a pixel counts as saturated.
  double quantum = 0;            // One code step at black, in linear light (the least noise).
  Encoding encoding;             // What the values were decoded from (LightsEncoding).
};

struct SphereWork {
  Eigen::Vector3d start{0, 0, 0};  // Hint or detection, {cx, cy, r}.
  bool from_hint = false;
  double confidence = 0;       // Detection's score.
  // Detection's other good circles that overlapped this one, best first: tried in turn when
  // this one shows no rim (a reflection's circle inside a chrome ball can outscore the ball).
  struct Alternate {
    Eigen::Vector3d geom{0, 0, 0};
    double score = 0;
  };
  std::vector<Alternate> alternates;
  double trust_px = 0;         // Trust region about `start` (hints) or the outline (detected).
  bool at_trust_edge = false;  // The outline wanted to leave the trust region ...
  double refused_px = 0;       // ... by this much (the largest of cx, cy, r).
  cv::Rect crop;               // Read from every image.
  std::vector<cv::Mat> greys;  // Per image: CV_32F grey crop, full scale 1.
  cv::Mat median, maximum;     // Composites of the crops.
  OutlineFit outline;
  RimModelFit rim;           // What the rim model found (rim_model.h).
  bool hint_stands = false;  // A hint the rim did not confirm: its circle is used as given.
  std::string circle_note;   // Which circle is used and why (overlays, lights.json).
  std::vector<HighlightObservation> obs;  // Per image.
  std::vector<LightStatus> status;        // Per image.
  std::vector<bool> by_hand;              // Per image: the highlight came from the manifest.
  double typical_peak = 0;                // Median peak of the clear highlights.
  bool diffuse = false;  // Most highlights were found in the top-hat: a white ball's shading.
};

// The closed form and (when asked) the Ceres refinement of one sphere: appends its SphereFit
// to result->spheres and its SphereLight to every result->images[i].spheres.
void SolveSphere(const SphereWork& sphere, const CameraModel& camera, const LightsOptions& options,
                 const Photometry& photometry, LightsResult* result);

// Per image: the light from the spheres with the best status (weighted by 1 / sigma^2), and
// with two or more clear spheres a triangulated near-light position.
void CombineSpheres(const CameraModel& camera, const LightsOptions& options, LightsResult* result);

// Images whose manifest gives the light by hand (light_by_hand): that light, status ok.
void ApplyHandLights(const Capture& capture, LightsResult* result);

// Counts, uncertainties and closed-form-versus-refined changes into result->summary; moves the
// crops into result->crops.
void Summarise(LightsResult* result, std::vector<SphereWork>* spheres);

}  // namespace ptm::lights
