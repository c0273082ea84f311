// The inner loop of the fit: for one pixel row of a band, every image's samples times the
// pseudo-inverse's column for that image, added into the row's coefficient accumulators.
//
// Everything here is planar per row (plane-major, pixels contiguous) so the loops over pixels
// vectorise: a row's samples are `channels` planes of `width` floats (R, G, B), and its
// accumulators are planes of `width` floats, converted to the Model's per-pixel layout once a
// band is done (ToModelLayout).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "model/model.h"

namespace ptm {

// One band's accumulators; pixel row r of the band starts at r * planes * width. For an
// interleaved pass (PassSpec::interleaved) rgb holds per row [term][x * channels + j], j the
// channel in the images' memory order (BGR).
struct Accumulators {
  int terms = 0;
  int channels = 3;
  int width = 0;
  bool use_rgb = false, use_lum = false, use_chroma = false;  // Which vectors are in use.
  bool zero_rgb = true;  // False for interleaved passes, whose products assign each row's rgb.
  std::vector<float> rgb;           // Per row: [channel * terms + term][x], the per-channel fit.
  std::vector<float> lum;           // Per row: [term][x], the luminance fit.
  std::vector<float> chroma_sum;    // Per row: [c][x], sum of per-image chroma (or of colours).
  std::vector<float> chroma_count;  // Per row: [x], samples in chroma_sum.
  // Sizes the vectors in use for `rows` rows and sets them to zero.
  void Zero(int rows);
};

// Band row samples for censoring, as floats (AccumulateRow's rows) or as the 8-bit values
// AccumulateRowU8 reads; (i, j) is element j of image i's row.
struct SampleRows {
  const std::vector<const float*>* floats = nullptr;
  const std::vector<const uint8_t*>* bytes = nullptr;
  size_t size() const { return floats ? floats->size() : bytes->size(); }
  float operator()(int i, size_t j) const {
    return floats ? (*floats)[i][j] : static_cast<float>((*bytes)[i][j]) / 255.0f;
  }
};

struct PassSpec {
  Factoring factoring = Factoring::kRgb;
  bool rgb = false;            // Accumulate per-channel products.
  bool interleaved = false;    // Rows (and rgb accumulators) in the images' interleaved order; rgb only.
  bool lum = false;            // Accumulate the luminance product.
  bool chroma = false;         // Accumulate chroma.
  bool chroma_average = true;  // Sum per-image chroma (else sum colours).
  const float* refit_chroma = nullptr;  // Luminance refitted against this chroma (Model layout).
};

// rows[i]: image i's samples for this pixel row, `channels` planes of `width` floats, or for an
// interleaved pass width x channels floats as the image stores them.
// pinv[i * terms + k]: the pseudo-inverse entry of term k for image i. `row` is the row within
// the band; `image_pixel0` the index of the row's first pixel in the whole image.
void AccumulateRow(const PassSpec& spec, const std::vector<const float*>& rows, const float* pinv, int row,
                   size_t image_pixel0, Accumulators* acc);

// Clipped samples are censored, not measured: the true value is at least the clip level. For
// each pixel and channel of band row `row` with samples at or above `clip_level`, replaces those
// samples by max(clip_level, prediction) and refits, `iterations` times (an EM iteration for
// censored least squares that needs only the shared pseudo-inverse: a += P[:, i] * change_i).
// `design[i * terms + k]` is the light matrix. Per-channel (rgb) accumulators only, planar or
// `interleaved`. `brightest`: the largest of the rows' samples at each position of a row (as
// BrightestOf keeps it), so that the pixels with no clipped sample are skipped at once.
// `level_scale`, when given: the rows were multiplied by per-pixel scales (level_scale[i][x]
// for image i and pixel x of the row), so image i clips at clip_level * level_scale[i][x].
void CensorClippedRow(const SampleRows& rows, const float* brightest, const float* design, const float* pinv,
                      float clip_level, int iterations, int row, bool interleaved, Accumulators* acc,
                      const std::vector<const float*>* level_scale = nullptr);

// Copies row 0 of `seg`, the accumulators of pixels [x0, x0 + seg.width) of a row (same
// terms, channels and vectors in use), into row `row` of `band`.
void ScatterSegment(const Accumulators& seg, int x0, int row, Accumulators* band);

// The interleaved per-channel pass straight from 8-bit rows (rows[i]: image i's row, count
// values as stored): the products of the samples (v / 255, as SampleDecoder has them) are
// assigned to the accumulators of band row `row`, as AccumulateRow would from converted rows,
// without whole rows of floats. PTM and HSH-4 keep 16 positions' sums in registers and take
// the bytes as integers against pinv / 255: the same sums to float rounding (other order).
// Other bases convert chunks of the rows in cache and sum exactly as AccumulateRow does. With
// `brightest` (count floats), also keeps the largest sample at each position (as BrightestOf
// would, exactly).
void AccumulateRowU8(const std::vector<const uint8_t*>& rows, const float* pinv, int row, float* brightest,
                     Accumulators* acc);

// brightest[j] = max(brightest[j], row[j]) for j < count: called on each image's row while it
// is still in cache.
inline void BrightestOf(const float* __restrict row, size_t count, float* __restrict brightest) {
  for (size_t j = 0; j < count; ++j) brightest[j] = row[j] > brightest[j] ? row[j] : brightest[j];
}

// Copies band row `row`'s plane accumulators of `planar` (planes x width) into per-pixel
// layout at `out` (width x planes).
void ToPixelLayout(const float* planar, int planes, int width, float* out);

// Band row accumulators of an interleaved pass, [term][x * channels + j] (BGR memory order),
// into Model layout at `out`: [x][channel (RGB)][term].
void InterleavedToPixelLayout(const float* a, int channels, int terms, int width, float* out);

}  // namespace ptm
