// Writes the layout's images as Deep Zoom pyramids and measures, on the full-size tiles as
// written (decoded again for JPEG), how far the viewer's default render of them is from the
// float model's: the numbers `ptm publish` prints and refuses a model by.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "capture/base/progress.h"
#include "model/model.h"
#include "model/model_rows.h"
#include "publish/compact.h"
#include "publish/dzi.h"

namespace ptm::publish {

struct TileOptions {
  int tile_size = 254;  // DZI tile core (256 with the overlap).
  int overlap = 1;      // Pixels shared with each neighbour (bilinear filtering across tiles).
  int jpeg_quality =
      95;  // For "jpg" images (90 missed the bounds on a 24 MP fit: docs/rendering.md)
  int overview_quality = 90;  // For the levels below the top two (a fitted first view's bytes).
  int png_level = 1;          // zlib level for "png" images (the fastest: see docs/rendering.md).
  int sample_step = 4;        // The fidelity check takes every sample_step-th pixel in x and y.
};

// Default-mode difference of the 8-bit planes against the float model, in display levels
// (0..255), over sampled valid pixels (every sample_step-th in x and y of every full-size
// tile, or of a checkerboard of them when there are more than 8) and CheckLights().
struct Fidelity {
  double mean_levels = 0, p99_levels = 0, max_levels = 0;
  double psnr_db = 0;  // Of the display values (0..1), clamped as ptm render clamps.
  long samples = 0;
};

struct TileSummary {
  long tiles = 0;
  uint64_t bytes = 0;
  Fidelity fidelity;
  double seconds_read = 0;      // Of the full size's float rows (the model file),
  double seconds_quantise = 0;  //   their quantisation and normals; the rest is tiles.
};

// The lights the check renders at: overhead, and four around the hemisphere.
std::vector<Eigen::Vector3d> CheckLights();

// Writes NAME.dzi and NAME_files/ for every image of `layout` (its ranges set) under `dir`:
// the full size a row of tiles at a time from a band of the model's rows (read, quantised,
// tiled, checked, halved), then the smaller levels from the half size. `coverage`: as
// BandCoverage. Throws InputError naming a file that cannot be read or written, UsageError
// for an odd tile size.
TileSummary WriteTiles(ModelRows& rows, const std::vector<uint8_t>* coverage,
                       const CompactLayout& layout, const std::filesystem::path& dir,
                       const TileOptions& options, Progress* progress);

}  // namespace ptm::publish
