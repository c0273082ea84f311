#include "fit/tile_pass.h"

#include <algorithm>
#include <opencv2/core.hpp>

namespace ptm {

void TileCache::Prepare(int row0, int rows) {
  const int t = tiles_->tile_px(), first = row0 / t, last = (row0 + rows - 1) / t;
  while (!rows_.empty() && rows_.begin()->first < first) rows_.erase(rows_.begin());
  for (int ty = first; ty <= last; ++ty) {
    if (rows_.count(ty)) continue;
    std::vector<TileSolve>& row = rows_[ty];
    row.resize(tiles_->cols());
    cv::parallel_for_(cv::Range(0, tiles_->cols()), [&](const cv::Range& r) {
      for (int tx = r.start; tx < r.end; ++tx) row[tx] = SolveTile(basis_, tiles_->DirectionsAt(tx, ty), options_);
    });
    for (const TileSolve& tile : row) {
      max_condition_ = std::max(max_condition_, tile.solve.condition);
      regularised_ += !tile.solve.warning.empty();
    }
  }
}

// Band row r (image row y) with near lamps: each image's decoded row (rows[i], interleaved or
// planar as `spec` says) divided by its irradiance, then each tile's segment accumulated with
// the tile's light matrix (and censored) and scattered into the band's row r.
void AccumulateTiledRow(const PassSpec& spec, const TileCache& cache, const Censor& censor, const SampleSpace& space,
                        const std::vector<float*>& rows, const float* brightest, int r, int y, Accumulators* acc) {
  const int n = static_cast<int>(rows.size()), w = acc->width, cn = acc->channels, t = cache.tiles().tile_px();
  const cv::Size size = cache.tiles().size();
  // Per thread and reused: this runs once per pixel row.
  thread_local std::vector<float> inverse, levels, compact;
  thread_local std::vector<const float*> seg_rows, scales;
  thread_local Accumulators seg;
  inverse.resize(static_cast<size_t>(n) * w);
  const bool proportional = space.Proportional();
  // The censoring's clip level of each sample, relative to the level: the inverse irradiance,
  // or in a space that is not light, the fit-space value of full scale so divided.
  const float* level_of = inverse.data();
  if (!proportional) levels.resize(static_cast<size_t>(n) * w), level_of = levels.data();
  for (int i = 0; i < n; ++i) {
    float* inv = inverse.data() + static_cast<size_t>(i) * w;
    InverseIrradianceRow(cache.lights(), i, y, 0, w, size, inv);
    float* v = rows[i];
    if (proportional) {
      if (spec.interleaved) {
        for (int x = 0; x < w; ++x)
          for (int j = 0; j < cn; ++j) v[x * cn + j] *= inv[x];
      } else {
        for (int c = 0; c < cn; ++c)
          for (int x = 0; x < w; ++x) v[c * w + x] *= inv[x];
      }
      continue;
    }
    float* level = levels.data() + static_cast<size_t>(i) * w;
    for (int x = 0; x < w; ++x) level[x] = space.ToFit(inv[x]);
    if (spec.interleaved) {
      for (int x = 0; x < w; ++x)
        for (int j = 0; j < cn; ++j) v[x * cn + j] = space.ToFit(v[x * cn + j] * inv[x]);
    } else {
      for (int c = 0; c < cn; ++c)
        for (int x = 0; x < w; ++x) v[c * w + x] = space.ToFit(v[c * w + x] * inv[x]);
    }
  }
  seg.terms = acc->terms, seg.channels = cn;
  seg.use_rgb = acc->use_rgb, seg.use_lum = acc->use_lum, seg.use_chroma = acc->use_chroma;
  seg.zero_rgb = acc->zero_rgb;
  seg_rows.resize(n), scales.resize(n);
  for (int tx = 0; tx * t < w; ++tx) {
    const int x0 = tx * t, sw = std::min(w, x0 + t) - x0;
    const TileSolve& tile = cache.At(tx, y);
    seg.width = sw;
    seg.Zero(1);
    if (spec.interleaved) {
      for (int i = 0; i < n; ++i) seg_rows[i] = rows[i] + static_cast<size_t>(x0) * cn;
    } else {  // Planar rows have planes w apart; the segment's must be sw apart.
      compact.resize(static_cast<size_t>(n) * cn * sw);
      for (int i = 0; i < n; ++i) {
        float* out = compact.data() + static_cast<size_t>(i) * cn * sw;
        for (int c = 0; c < cn; ++c) std::copy_n(rows[i] + static_cast<size_t>(c) * w + x0, sw, out + c * sw);
        seg_rows[i] = out;
      }
    }
    AccumulateRow(spec, seg_rows, tile.pinv_cols.data(), 0, static_cast<size_t>(y) * w + x0, &seg);
    if (censor.on) {  // Per-channel passes only, which are interleaved.
      for (int i = 0; i < n; ++i) scales[i] = level_of + static_cast<size_t>(i) * w + x0;
      SampleRows samples;
      samples.floats = &seg_rows;
      CensorClippedRow(samples, brightest + static_cast<size_t>(x0) * cn, tile.design_cols.data(),
                       tile.pinv_cols.data(), censor.level, censor.iterations, 0, true, &seg, &scales);
    }
    ScatterSegment(seg, x0, r, acc);
  }
}

}  // namespace ptm
