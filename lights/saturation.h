// The effective saturation (clip) level of a capture, estimated from its images.
//
// A lossless file holds a clipped pixel at full scale. A lossy one (JPEG) rings inside a
// clipped region: it decodes some of the region's pixels a few levels below full scale, and
// those are lower bounds, not measurements. The evidence is a pixel below full scale that lies
// between two full-scale pixels, across it in a row, a column or a diagonal. A lamp's lobe is
// unimodal, so the area where it clips is convex and whatever lies between two clipped pixels
// clipped too: such a pixel is below full scale only by what the encoding did. The capture's
// ringing depth is a high quantile of those pixels' deficits (levels below full scale), and
// its level is the bit depth's level (SaturationLevel) less that depth: never above it, and
// equal to it where nothing rings (lossless data, 16-bit and float images).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ptm::lights {

// The evidence of a capture's images, summed over them.
struct ClipEvidence {
  // deficits[0]: pixels at full scale; deficits[d > 0]: pixels d levels below full scale that
  // lie between two full-scale pixels (across them in a row, a column or a diagonal), up to
  // the deepest ringing counted; the last bin holds every deeper one.
  std::vector<long> deficits;
  void Merge(const ClipEvidence& other);
};

// Adds the evidence of `code` (CV_32F code values, full scale 1, NaN not valid: a
// GreyCrop before decoding) of an image of `depth` (CV_8U or CV_16U) to `evidence`.
void AddClipEvidence(const cv::Mat& code, int depth, ClipEvidence* evidence);

struct ClipLevel {
  double level = HUGE_VAL;  // Code value (full scale 1) at or above which a pixel is clipped.
  int depth_levels = 0;     // How many levels below full scale the ringing reaches.
  long full_scale = 0;      // Pixels at full scale ...
  long between = 0;         // ... a little below it between two of them (the ringing) ...
  long details = 0;         // ... and far below it (a dark detail: not counted).
  std::string note;         // What was estimated and from what, for lights.json.
};

// The level of a capture of `depth` from its evidence (float images: HUGE_VAL, no clipping).
ClipLevel EstimateClipLevel(const ClipEvidence& evidence, int depth);

}  // namespace ptm::lights
