// FindLights' passes over the images before the outlines (lights.cpp): detection and the
// spheres' crops; and the helpers they share with it.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/valid_mask.h"
#include "lights/image_stack.h"
#include "lights/lights.h"
#include "lights/saturation.h"
#include "lights/work.h"

namespace ptm::lights {

// "centre (x, y), radius r px".
std::string Describe(const Eigen::Vector3d& g);
// A sphere's work started at `geom`, a hint's or detection's, with its trust region.
SphereWork StartAt(const Eigen::Vector3d& geom, bool from_hint, const LightsOptions& o);

// Detection: a downsampled stack of evenly spaced images, Hough candidates, highlight test.
// Each sphere kept carries, as alternates, the other good candidates it overlapped, best first.
std::vector<SphereWork> DetectPass(const std::vector<std::filesystem::path>& paths, cv::Size size,
                                   int depth, ValidMasks& masks, const LightsOptions& o,
                                   LightsSummary* summary, DetectionView* view);

// Reads every image once and keeps each sphere's grey crop, in linear light, NaN where the
// image's validity mask says the camera did not see; `clip` (unless null) gets the crops'
// evidence of their clip level (saturation.h).
void CropPass(const std::vector<std::filesystem::path>& paths, cv::Size size,
              const LinearDecoder& decoder, ValidMasks& masks, const LightsOptions& o,
              std::vector<SphereWork>* spheres, ClipEvidence* clip, LightsSummary* summary);

}  // namespace ptm::lights
