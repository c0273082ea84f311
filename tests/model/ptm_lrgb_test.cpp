// LRGB export of saturated colours: the malzbender chroma (C / mean C) exceeds 1 there, and
// the writer must rescale it per pixel rather than clip it.
#include <gtest/gtest.h>

#include "model/ptm_format.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

TEST(PtmLrgb, SaturatedChromaAboveOneIsRescaledNotClipped) {
  test::TempDir dir;
  Model m = test::RandomModel(8, 4, Basis::kPtm, Factoring::kMalzbender, 9, -0.05f, 0.05f);
  for (size_t p = 0; p < m.Pixels(); ++p) {
    m.coeffs[p * 6 + 5] = 0.3f;  // Luminance around 0.3.
    float* c = m.chroma.data() + p * 3;
    c[0] = 2.4f, c[1] = 0.5f, c[2] = 0.1f;  // A saturated red: mean 1, red 2.4 times it.
  }
  WritePtm(dir / "m.ptm", m, PtmFormat::kLrgb);
  const Model back = ReadPtm(dir / "m.ptm");
  // 8-bit chroma (half a level of 255 on the 0..1 chroma, times L ~ 0.3, plus the luminance
  // quantisation of about one step of the small coefficient range): 3 levels of 255 bounds it.
  const double worst = test::MaxRenderDifference(m, back, test::HemisphereLights(12));
  EXPECT_LT(worst, 3.0 / 255) << "worst difference " << worst * 255 << " levels";
}

}  // namespace
}  // namespace ptm
