// The fit's pass for near lamps (fit/lamps.h): each tile of pixels its own light matrix,
// solved as the bands reach it, and each sample divided by its irradiance.
#pragma once

#include <map>
#include <vector>

#include "fit/accumulate.h"
#include "fit/lamps.h"
#include "fit/samples.h"

namespace ptm {

// Censoring of clipped samples, when on: the level at and above which a sample is clipped.
struct Censor {
  bool on = false;
  float level = 1.0f;
  int iterations = 3;
};

// The light matrices of the tiles of near lamps (fit/lamps.h), solved a row of tiles at a time
// as the bands reach them and dropped once passed: a few rows of tiles are held, never all.
class TileCache {
 public:
  TileCache(const FitLights& lights, const LightTiles& tiles, Basis basis, const LightSolveOptions& options)
      : lights_(&lights), tiles_(&tiles), basis_(basis), options_(options) {}
  // Makes the tiles of image rows [row0, row0 + rows) ready.
  void Prepare(int row0, int rows);
  const TileSolve& At(int tx, int y) const { return rows_.at(y / tiles_->tile_px())[tx]; }
  const LightTiles& tiles() const { return *tiles_; }
  const FitLights& lights() const { return *lights_; }
  double max_condition() const { return max_condition_; }
  long regularised() const { return regularised_; }

 private:
  const FitLights* lights_;
  const LightTiles* tiles_;
  Basis basis_;
  LightSolveOptions options_;
  std::map<int, std::vector<TileSolve>> rows_;
  double max_condition_ = 0;
  long regularised_ = 0;
};

// Band row r (image row y) with near lamps: each image's decoded row (rows[i], interleaved or
// planar as `spec` says) divided by its irradiance, then each tile's segment accumulated with
// the tile's light matrix (and censored) and scattered into the band's row r. When `space` is
// not proportional to light (code values of sRGB photographs), the rows hold linear light and
// each sample becomes space.ToFit(light / irradiance), clipping at space.ToFit(1 / irradiance).
void AccumulateTiledRow(const PassSpec& spec, const TileCache& cache, const Censor& censor, const SampleSpace& space,
                        const std::vector<float*>& rows, const float* brightest, int r, int y, Accumulators* acc);

}  // namespace ptm
