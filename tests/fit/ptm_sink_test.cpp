// A fit streamed to a .ptm through PtmSink (half-float storage, model/ptm_sink.h) gives the file
// the float model would: same header but for the half rounding of the extremes, every render
// within the quantisation bound of the float model, the same residual statistics.
#include "model/ptm_sink.h"

#include <gtest/gtest.h>

#include <fstream>

#include "capture/base/error.h"
#include "fit/fitter.h"
#include "tests/model/ptm_bound.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

// Each coefficient of a written model is within half a step (scale_k output units) of the float
// value by rounding, 1.004 steps for a plane's extreme (ptm_format_test.cpp explains); the half
// adds at most 2^-11 of the coefficient's largest magnitude, which is at most 255 steps: 1/8 of
// a step. Chroma bytes: ptm_bound.h.
constexpr double kStepsPerCoefficient = 1.005 + 0.125;
// The half-rounded extremes move each written scale by at most 2^-11 relative.
constexpr double kScaleTolerance = 1.0 / 2048;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

void ExpectSinkMatchesModel(Factoring factoring, PtmFormat format, int height = 13) {
  test::TempDir dir;
  // An odd width: rows of 37 x 6 values exercise the vector loops' tails. A height over 16
  // rows spans several bands (the fitter decodes one while it finishes the other).
  const Model truth = test::RandomModel(37, height, Basis::kPtm, factoring, 3, -0.25f, 0.35f);
  const auto lights = test::HemisphereLights(20);
  const auto images = test::WriteModelImages(dir.path(), truth, lights, ".png");
  FitOptions options;
  options.basis = "ptm";
  options.factoring = factoring;
  options.quiet = true;
  Model fitted;
  const FitSummary by_model = FitModel(images, lights, options, &fitted);
  const fs::path scratch_dir = dir / "scratch";
  fs::create_directory(scratch_dir);
  PtmSink sink(format, scratch_dir);
  const FitSummary by_sink = FitToSink(images, lights, options, &sink);
  // The halves live in an unlinked scratch file: nothing in the folder, during or after.
  EXPECT_TRUE(fs::is_empty(scratch_dir));
  EXPECT_DOUBLE_EQ(by_sink.residual_rms, by_model.residual_rms);
  EXPECT_DOUBLE_EQ(by_sink.residual_max, by_model.residual_max);
  sink.Write(dir / "sink.ptm");
  WritePtm(dir / "model.ptm", fitted, format);
  const std::string sink_file = Slurp(dir / "sink.ptm"), model_file = Slurp(dir / "model.ptm");
  ASSERT_EQ(sink_file.size(), model_file.size());
  const std::vector<double> scale = test::ScalesOf(sink_file), model_scale = test::ScalesOf(model_file);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(scale[k], model_scale[k], kScaleTolerance * model_scale[k]) << k;

  test::ExpectRendersWithinBound(fitted, ReadPtm(dir / "sink.ptm"), scale, kStepsPerCoefficient,
                                 test::HemisphereLights(9, 20, 80));
}

TEST(PtmSink, RgbFileMatchesTheFloatModelsWithinQuantisation) {
  ExpectSinkMatchesModel(Factoring::kRgb, PtmFormat::kRgb);
}

TEST(PtmSink, LrgbFileMatchesTheFloatModelsWithinQuantisation) {
  ExpectSinkMatchesModel(Factoring::kMalzbender, PtmFormat::kLrgb);
}

TEST(PtmSink, RgbFileOfSeveralBandsMatchesTheFloatModel) {
  ExpectSinkMatchesModel(Factoring::kRgb, PtmFormat::kRgb, 41);
}

TEST(PtmSink, LrgbFileOfSeveralBandsMatchesTheFloatModel) {
  ExpectSinkMatchesModel(Factoring::kMalzbender, PtmFormat::kLrgb, 41);
}

TEST(PtmSink, NamesAScratchFolderItCannotUse) {
  test::TempDir dir;
  Model shape;
  shape.width = 4, shape.height = 2;
  shape.basis = Basis::kPtm;
  PtmSink sink(PtmFormat::kRgb, dir / "missing");
  try {
    sink.Begin(shape);
    FAIL() << "a scratch file in a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

TEST(PtmSink, RefusesFitsAPtmCannotHold) {
  Model shape;
  shape.width = 4, shape.height = 2;
  shape.basis = Basis::kHsh9;
  PtmSink sink(PtmFormat::kRgb);
  EXPECT_THROW(sink.Begin(shape), InputError);
  shape.basis = Basis::kPtm;
  PtmSink lrgb(PtmFormat::kLrgb);
  EXPECT_THROW(lrgb.Begin(shape), InputError);  // LRGB of a per-channel fit.
}

}  // namespace
}  // namespace ptm
