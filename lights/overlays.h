// Pictures for checking the lights stage by eye, drawn with OpenCV into DIR/overlays/:
//   NNN_<image>.png    each sphere's crop (enlarged, display gamma) with the fitted outline
//                      (green; the closed-form circle thin blue), the centroid (yellow ring),
//                      the refined highlight (red cross), the reflected direction projected on
//                      the image (cyan arrow from the centre) and a caption
//   polar.png          every direction on the hemisphere seen from above (x right, y up),
//                      elevation rings at 0/30/60 degrees, coloured by status
//   contact_sheet.png  all the per-image overlays as thumbnails (up to 400 images)
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "lights/lights.h"

namespace ptm::lights {

// One image's overlay (all spheres side by side), BGR 8-bit.
cv::Mat DrawImageOverlay(const LightsResult& result, size_t image);

// The polar plot, BGR 8-bit, `size` pixels square.
cv::Mat DrawPolarPlot(const LightsResult& result, int size = 600);

// Writes the files above atomically; returns how many.
// What detection considered: its median image with every candidate circle (grey, rejected;
// green, kept) labelled with its confidence; empty when the spheres came from hints.
cv::Mat DrawDetection(const LightsResult& result);

int WriteOverlays(const std::filesystem::path& dir, const LightsResult& result, bool quiet);

}  // namespace ptm::lights
