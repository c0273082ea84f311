// `ptm publish`: a model as a static web site, one folder any static file server serves
// (docs/rendering.md, "Publishing on the web"; the layout in docs/formats.md):
//   index.html, ptmkit-viewer.js, ptmkit-viewer.css   the page and our WebGL2 viewer
//   model.json                                        the compact form (ptmkit-compact)
//   planes_N.dzi, planes_N_files/LEVEL/COL_ROW.jpg    a Deep Zoom pyramid per image
//   README.txt                                        how to serve and embed it
// The folder is written under a temporary name beside the target and renamed at the end.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/model.h"
#include "model/model_rows.h"
#include "publish/compact.h"
#include "publish/tiles.h"

namespace ptm::publish {

struct PublishOptions {
  std::string title;                // The page's heading (default: the model file's name).
  std::string credit;               // Shown under the view; empty: none.
  std::string license;              // Shown under the view (a URL becomes a link); empty: none.
  std::string tile_format = "jpg";  // "jpg" (small, lossy) or "png" (the 8-bit planes exactly).
  TileOptions tiles;                // Tile size, overlap, JPEG quality.
  double clip_fraction = 1e-4;  // Of each plane's values left out of its range (SetPlaneRanges).
  bool force = false;           // Replace an existing non-empty output folder.
  bool quiet = false;           // No progress on stderr.
  // Per pixel, 0 where the model has no valid data (shown transparent); null: the model's
  // coverage channel where it has one (an empty pixel: coverage 0), else every pixel valid.
  const std::vector<uint8_t>* coverage = nullptr;
  double max_mean_levels = 2.0;  // Refuse when the default render's mean difference
  double max_p99_levels = 6.0;   //   or its 99th percentile exceeds these (Fidelity).
};

struct PublishSummary {
  CompactLayout layout;
  TileSummary tiles;
  int levels = 0;
  uint64_t site_bytes = 0;    // Every file written.
  double seconds = 0;         // All of PublishModel; of which
  double seconds_planes = 0;  //   the planes' ranges (reading the rows they sample),
  double seconds_tiles = 0;   //   the pyramids: reading the model's rows, quantising them
                              //   (tiles.seconds_read, seconds_quantise), tiles, the check.
};

// Writes the site for the model that `rows` reads band by band (from `source`, named in
// messages) to `out`: the rows the planes' ranges sample, then every row once, a tile row at
// a time; the float model is never held whole. Throws InputError (exit 2, nothing written)
// for a model the viewer cannot show (the reason named), a 8-bit form that would show it
// beyond the bounds above, a damaged row, an existing non-empty `out` without `force`, or a
// folder that cannot be written.
PublishSummary PublishModel(ModelRows& rows, const std::string& source,
                            const std::filesystem::path& out, const PublishOptions& options);
// The same for a model in memory.
PublishSummary PublishModel(const Model& model, const std::string& source,
                            const std::filesystem::path& out, const PublishOptions& options);

// The page: index.html with the title, credit and licence escaped into it.
std::string IndexHtml(const PublishOptions& options);
// The README written into the site.
std::string SiteReadme(const PublishOptions& options, const CompactLayout& layout);

}  // namespace ptm::publish
