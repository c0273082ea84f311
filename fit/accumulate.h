// The inner loop of the fit: adds one batch of images' samples, times the pseudo-inverse's
// columns for those images, into every pixel's coefficient accumulators.
#pragma once

#include <vector>

#include "fit/model.h"

namespace ptm {

struct Accumulators {
  int terms = 0;
  int channels = 3;
  std::vector<float> rgb;           // [pixel][channel][term]: per-channel fit.
  std::vector<float> lum;           // [pixel][term]: luminance fit.
  std::vector<float> chroma_sum;    // [pixel][3]: sum of per-image chroma (or of colours).
  std::vector<float> chroma_count;  // [pixel]: samples in chroma_sum.
};

struct PassSpec {
  Factoring factoring = Factoring::kRgb;
  bool rgb = false;            // Accumulate per-channel products.
  bool lum = false;            // Accumulate the luminance product.
  bool chroma = false;         // Accumulate chroma.
  bool chroma_average = true;  // Sum per-image chroma (else sum colours).
  const std::vector<float>* refit_chroma = nullptr;  // Luminance refitted against this chroma.
};

// rows[b] holds width * channels normalised samples (RGB) of image b of the batch for the
// pixel row starting at `pixel0`; pinv_cols[b * terms + k] is the pseudo-inverse entry of
// term k for that image.
void AccumulateRow(const PassSpec& spec, const std::vector<const float*>& rows, const float* pinv_cols,
                   int width, size_t pixel0, Accumulators* acc);

}  // namespace ptm
