#include "lights/saturation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "capture/codecs/image_io.h"
#include "lights/image_stack.h"

namespace ptm::lights {
namespace {

// Pixels between full-scale ones that make a capture's ringing: at least this many, and this
// share of its full-scale pixels (a JPEG 95 chrome ball: 35 of 203; lossless captures: none).
constexpr long kMinRingingPixels = 5;
constexpr double kMinRingingShare = 0.01;
// The depth is this quantile of their deficits: nearly all of what rang, not a stray outlier.
constexpr double kDepthQuantile = 0.95;
// A deficit deeper than this share of full scale (at most kMaxRingingLevels) is not ringing
// (bench/lights_real.sh's JPEG 75 chrome_dark rings at most 18 levels of 255) but a dark
// detail between two clipped areas, a window's mullion: it is left out.
constexpr double kMaxDepthShare = 0.125;
constexpr int kMaxRingingLevels = 1024;

// The deepest deficit counted as ringing; the histogram's last bin, one deeper, holds the rest.
int Deepest(int depth) {
  return std::min(kMaxRingingLevels, static_cast<int>(kMaxDepthShare * FullScale(depth)));
}

}  // namespace

void ClipEvidence::Merge(const ClipEvidence& other) {
  if (deficits.size() < other.deficits.size()) deficits.resize(other.deficits.size(), 0);
  for (size_t d = 0; d < other.deficits.size(); ++d) deficits[d] += other.deficits[d];
}

void AddClipEvidence(const cv::Mat& code, int depth, ClipEvidence* evidence) {
  if (depth != CV_8U && depth != CV_16U) return;
  const double fs = FullScale(depth);
  const float top = static_cast<float>(SaturationLevel(depth));
  std::vector<long>& bins = evidence->deficits;
  if (bins.size() < static_cast<size_t>(Deepest(depth) + 2))
    bins.resize(static_cast<size_t>(Deepest(depth) + 2), 0);
  const int last = static_cast<int>(bins.size()) - 1;
  for (int r = 1; r + 1 < code.rows; ++r)
    for (int c = 1; c + 1 < code.cols; ++c) {
      const float v = code.at<float>(r, c);
      if (!std::isfinite(v)) continue;
      if (v >= top) {
        ++bins[0];
        continue;
      }
      // Between two full-scale pixels across it (a row, a column or a diagonal).
      bool between = false;
      for (const auto& [dr, dc] : {std::pair{0, 1}, {1, 0}, {1, 1}, {1, -1}})
        between |= code.at<float>(r - dr, c - dc) >= top && code.at<float>(r + dr, c + dc) >= top;
      if (!between) continue;
      const int d = static_cast<int>(std::lround((1 - v) * fs));
      ++bins[static_cast<size_t>(std::clamp(d, 0, last))];
    }
}

ClipLevel EstimateClipLevel(const ClipEvidence& evidence, int depth) {
  ClipLevel out;
  out.level = SaturationLevel(depth);
  if (!std::isfinite(out.level)) {
    out.note = "float images: nothing counts as clipped";
    return out;
  }
  const double fs = FullScale(depth);
  std::vector<long> bins = evidence.deficits;
  bins.resize(std::max<size_t>(bins.size(), 2), 0);
  const size_t deeper = bins.size() - 1;
  out.full_scale = bins[0];
  for (size_t d = 1; d < deeper; ++d) out.between += bins[d];
  out.details = bins[deeper];
  char text[320];
  // Lossless data has none (a lobe's clipped area is convex); a pixel or two of noise at a
  // clipped edge is not ringing.
  if (out.between < kMinRingingPixels || out.between < kMinRingingShare * out.full_scale) {
    std::snprintf(text, sizeof(text),
                  "the bit depth's: %ld pixels at full scale, %ld a little below it between two "
                  "of them (no ringing), %ld far below (details, not ringing)",
                  out.full_scale, out.between, out.details);
    out.note = text;
    return out;
  }
  const double want = kDepthQuantile * static_cast<double>(out.between);
  long seen = 0;
  size_t d = 1;
  while (d + 1 < deeper && (seen += bins[d]) < want) ++d;
  out.depth_levels = static_cast<int>(d);
  out.level = SaturationLevel(depth) - out.depth_levels / fs;
  std::snprintf(text, sizeof(text),
                "%d levels below full scale (%.0f): %ld pixels at full scale, %ld a little below "
                "it between two of them (a lossy encoding's ringing), %.0f%% of those at most %d "
                "below; %ld far below (details, not ringing)",
                out.depth_levels, fs, out.full_scale, out.between, 100 * kDepthQuantile,
                out.depth_levels, out.details);
  out.note = text;
  return out;
}

}  // namespace ptm::lights
