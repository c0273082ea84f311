// The vectorised learned-model evaluation (EvalLearnedPixels, what the CPU renderer uses) against
// the per-pixel sums of EvalPixel, for every plane count (every tail of the 8-wide chunks).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bench/bench_models.h"
#include "model/model.h"

namespace ptm {
namespace {

TEST(LearnedEval, VectorisedRowsEqualPerPixelSumsForEveryPlaneCount) {
  for (int planes = 1; planes <= kMaxLearnedPlanes; ++planes) {
    Model m;
    bench::FillRandomLearnedModel(/*width=*/7, /*height=*/7, planes, &m, /*lights=*/12);
    float w[kMaxLightWeights];
    EvalLightWeights(m, Eigen::Vector3d(0.3, -0.2, 0.9), w);
    // A row of 7 pixels, then the whole model as one run (its last pixel is the buffer's end:
    // a read past it would be caught by address sanitiser builds).
    for (const auto& [first, count] : {std::pair<size_t, int>{7, 7}, {0, 49}}) {
      std::vector<float> fast(3 * count, -1.0f);
      EvalLearnedPixels(m, first, count, w, fast.data());
      for (int i = 0; i < count; ++i) {
        float slow[3];
        EvalPixel(m, first + i, w, slow);
        for (int c = 0; c < 3; ++c) {
          // Float sums of up to 64 products in a different order: a few ulps of their sizes
          // (|w| |a| <= 0.1, so 1e-5 absolute is ~100 ulps of the largest term and far below
          // one 16-bit level, 1.5e-5).
          EXPECT_NEAR(fast[3 * i + c], slow[c], 1e-5f) << "planes " << planes << " pixel " << first + i << " channel " << c;
        }
      }
    }
  }
}

}  // namespace
}  // namespace ptm
