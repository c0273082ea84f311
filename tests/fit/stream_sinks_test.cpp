// The streaming sinks of every model format (model/rti_sink.h, model/exr_sink.h, model/convert_sink.h)
// write the files the in-memory writers write for the same fit, byte for byte; an unfinished
// write leaves nothing behind; basis selection reads only the sampled rows, with the same result.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "capture/base/error.h"
#include "model/convert_sink.h"
#include "fit/evaluate.h"
#include "model/exr_sink.h"
#include "fit/fitter.h"
#include "model/model_io.h"
#include "model/rti_format.h"
#include "model/rti_sink.h"
#include "fit/sample_set.h"
#include "capture/codecs/image_io.h"
#include "fit/sample_set.h"
#include "tests/support/test_support.h"
#include "capture/codecs/image_io.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

struct Capture {
  test::TempDir dir;
  std::vector<Eigen::Vector3d> lights = test::HemisphereLights(24);
  std::vector<fs::path> images;
};

// A 37-pixel-wide (odd: vector loop tails), 41-row (three bands of 16) capture of a random model.
void Simulate(Capture* c, Basis basis, Factoring factoring, const std::string& extension = ".png") {
  const Model truth = test::RandomModel(37, 41, basis, factoring, 5, -0.2f, 0.35f);
  c->images = test::WriteModelImages(c->dir.path(), truth, c->lights, extension);
}

FitOptions Options(const std::string& basis, Factoring factoring) {
  FitOptions o;
  o.basis = basis;
  o.factoring = factoring;
  o.quiet = true;
  return o;
}

// Two .rti files of one fit agree coefficient by coefficient within `steps` of each term's 8-bit
// step (its range over 255, taken from `b`'s values).
void ExpectRtisAgree(const fs::path& a_path, const fs::path& b_path, double steps) {
  const Model a = ReadRti(a_path), b = ReadRti(b_path);
  ASSERT_EQ(a.coeffs.size(), b.coeffs.size());
  const size_t terms = b.Terms(), n = b.coeffs.size();
  std::vector<double> lo(terms, 1e300), hi(terms, -1e300);
  for (size_t j = 0; j < n; ++j)
    lo[j % terms] = std::min<double>(lo[j % terms], b.coeffs[j]), hi[j % terms] = std::max<double>(hi[j % terms], b.coeffs[j]);
  double worst = 0;
  for (size_t j = 0; j < n; ++j) {
    const double step = std::max(hi[j % terms] - lo[j % terms], 1e-12) / 255;
    worst = std::max(worst, std::abs(a.coeffs[j] - b.coeffs[j]) / step);
  }
  EXPECT_LE(worst, steps) << a_path << " against " << b_path;
}

// The sink keeps halves (model/rti_sink.h): each coefficient moves by at most 1/8 of a step
// before quantisation and the ranges by as much, so a byte may round the other way: the
// streamed file's coefficients lie within 1 + 1/8 steps of WriteRti's of the float model
// (1.2 with the ranges' own shift), and the residuals, taken from the floats, are the same.
constexpr double kHalfRoundedSteps = 1.2;

TEST(RtiSink, WritesWhatWriteRtiWritesWithinTheHalvesRounding) {
  Capture c;
  Simulate(&c, Basis::kHsh9, Factoring::kRgb);
  const FitOptions o = Options("hsh9", Factoring::kRgb);
  Model fitted;
  const FitSummary by_model = FitModel(c.images, c.lights, o, &fitted);
  const fs::path scratch = c.dir / "scratch";
  fs::create_directory(scratch);
  RtiSink sink(scratch);
  const FitSummary by_sink = FitToSink(c.images, c.lights, o, &sink);
  EXPECT_TRUE(fs::is_empty(scratch));  // The halves live in an unlinked file.
  EXPECT_DOUBLE_EQ(by_sink.residual_rms, by_model.residual_rms);
  sink.Write(c.dir / "sink.rti");
  WriteRti(c.dir / "model.rti", fitted);
  ASSERT_EQ(fs::file_size(c.dir / "sink.rti"), fs::file_size(c.dir / "model.rti"));
  ASSERT_GT(fs::file_size(c.dir / "model.rti"), 37u * 41 * 27);
  ExpectRtisAgree(c.dir / "sink.rti", c.dir / "model.rti", kHalfRoundedSteps);
}

// The quantiser rounds as the writer always did, std::lround of the scaled value clamped to a
// byte, including values exactly half way (which lround takes away from zero) and beyond range.
TEST(RtiSink, QuantisesAsLroundDid) {
  const std::vector<float> scale = {1.0f, 0.3f, 0.0f}, bias = {-0.5f, 0.1f, 0.25f};
  std::vector<float> a;
  for (int b = -3; b <= 260; ++b)
    for (double f : {0.0, 0.25, 0.5, 0.75, 0.4999999, 0.5000001})
      for (int k = 0; k < 3; ++k) a.push_back(static_cast<float>((b + f) / 255.0 * scale[k] + bias[k]));
  // Whole blocks of 4 pixels (vector code), and a tail of 3 pixels after them (scalar code).
  a.resize(a.size() + 9, 0.2f);
  std::vector<uint8_t> out(a.size());
  internal::QuantiseRti(a.data(), a.size(), scale, bias, out.data());
  for (size_t j = 0; j < a.size(); ++j) {
    const size_t k = j % 3;
    const double x = (static_cast<double>(a[j]) - bias[k]) / scale[k] * 255.0;
    const uint8_t expected = scale[k] == 0 ? 0 : static_cast<uint8_t>(std::clamp<long>(std::lround(x), 0, 255));
    ASSERT_EQ(out[j], expected) << j << " " << x;
  }
}

TEST(RtiSink, RefusesFitsAnRtiCannotHold) {
  Model shape;
  shape.width = 4, shape.height = 2;
  shape.basis = Basis::kPtm;
  RtiSink sink;
  EXPECT_THROW(sink.Begin(shape), InputError);
  shape.basis = Basis::kHsh4;
  shape.factoring = Factoring::kMalzbender;
  EXPECT_THROW(sink.Begin(shape), InputError);
}

void ExpectExrStreamsAsWritten(const std::string& basis, Factoring factoring) {
  Capture c;
  Basis b = Basis::kHsh16;
  ASSERT_TRUE(ParseBasis(basis, &b));
  Simulate(&c, b, factoring);
  const FitOptions o = Options(basis, factoring);
  Model fitted;
  FitModel(c.images, c.lights, o, &fitted);
  ExrSink sink(c.dir / "sink.exr");
  FitToSink(c.images, c.lights, o, &sink);
  EXPECT_FALSE(fs::exists(c.dir / "sink.exr"));  // Only after Finish.
  sink.Finish();
  WriteNativeModel(c.dir / "model.exr", fitted);
  EXPECT_TRUE(Slurp(c.dir / "sink.exr") == Slurp(c.dir / "model.exr")) << "streamed .exr differs";
  // And read back, the very floats of the in-memory fit.
  const Model back = ReadNativeModel(c.dir / "sink.exr");
  ASSERT_EQ(back.coeffs.size(), fitted.coeffs.size());
  EXPECT_TRUE(std::equal(back.coeffs.begin(), back.coeffs.end(), fitted.coeffs.begin()));
  EXPECT_TRUE(std::equal(back.chroma.begin(), back.chroma.end(), fitted.chroma.begin()));
  EXPECT_EQ(back.basis, fitted.basis);
  EXPECT_EQ(back.factoring, fitted.factoring);
}

TEST(ExrSink, PerChannelHsh16FileIsWriteNativeModels) { ExpectExrStreamsAsWritten("hsh16", Factoring::kRgb); }
TEST(ExrSink, MalzbenderPtmFileIsWriteNativeModels) { ExpectExrStreamsAsWritten("ptm", Factoring::kMalzbender); }
TEST(ExrSink, PlaneRefitFileIsWriteNativeModels) { ExpectExrStreamsAsWritten("hsh9", Factoring::kPlane); }

TEST(ExrSink, AnUnfinishedWriteLeavesNoFile) {
  test::TempDir dir;
  Model shape;
  shape.width = 8, shape.height = 40;
  shape.basis = Basis::kHsh4;
  {
    ExrSink sink(dir / "model.exr");
    sink.Begin(shape);
    std::fill_n(sink.Coeffs(0, 16), 16 * 8 * 12, 0.5f);
    sink.Commit(0, 16);
    EXPECT_THROW(sink.Finish(), InputError);  // 16 of 40 rows.
  }  // The fit failed, say: the sink goes.
  EXPECT_TRUE(fs::is_empty(dir.path())) << "a temporary or a half model was left";
}

TEST(ExrSink, AFailedFitLeavesNoFile) {
  Capture c;
  Simulate(&c, Basis::kHsh4, Factoring::kRgb);
  // The last image cut short: the fit fails on its last band, after the first bands were written.
  const std::string bytes = Slurp(c.images.back());
  std::ofstream(c.images.back(), std::ios::binary | std::ios::trunc).write(bytes.data(), bytes.size() * 3 / 4);
  const fs::path out = c.dir / "out" / "model.exr";
  fs::create_directory(out.parent_path());
  {
    ExrSink sink(out);
    EXPECT_THROW(FitToSink(c.images, c.lights, Options("hsh4", Factoring::kRgb), &sink), InputError);
  }
  EXPECT_TRUE(fs::is_empty(out.parent_path()));
}

TEST(RgbConvertingSink, PlaneFitStreamsToTheRtiConvertToRgbGives) {
  Capture c;
  Simulate(&c, Basis::kHsh9, Factoring::kPlane);
  const FitOptions o = Options("hsh9", Factoring::kPlane);
  Model fitted;
  FitModel(c.images, c.lights, o, &fitted);
  WriteRti(c.dir / "model.rti", ConvertToRgb(fitted, fitted.basis, c.lights));
  RtiSink rti(c.dir.path());
  RgbConvertingSink sink(&rti, c.lights);
  FitToSink(c.images, c.lights, o, &sink);
  rti.Write(c.dir / "sink.rti");
  ExpectRtisAgree(c.dir / "sink.rti", c.dir / "model.rti", kHalfRoundedSteps);
}

// Basis selection decodes each photograph once: its samples are those of the whole decoded
// images (so the scores and the choice are), and the fit replays the decoded bands, giving the
// very model a fit of that basis decoding the photographs gives. Exact: the same bytes go in.
void ExpectRecordedCaptureFitsAsDecoded(const std::string& ext, const std::string& scratch_dir,
                                        size_t expected_warnings, bool replay = true) {
  Capture c;
  const Model truth = test::RandomModel(200, 150, Basis::kHsh9, Factoring::kRgb, 9, -0.2f, 0.35f);
  c.images = test::WriteModelImages(c.dir.path(), truth, c.lights, ext);
  FitOptions o = Options("auto", Factoring::kRgb);
  o.scratch_dir = scratch_dir.empty() ? c.dir.path().string() : scratch_dir;
  o.replay_decoded = replay;
  Model fitted;
  const FitSummary summary = FitModel(c.images, c.lights, o, &fitted);
  EXPECT_EQ(summary.warnings.size(), expected_warnings) << ext;
  SampleSet full;
  full.Choose(200, 150, o.sample_pixels, 3, static_cast<int>(c.images.size()));
  const SampleDecoder decoder(CV_8U);
  for (size_t i = 0; i < c.images.size(); ++i)
    full.GatherBand(ReadImage(c.images[i]), 0, 150, 200, static_cast<int>(i), decoder);
  FitLights distant;
  distant.directions = c.lights;
  const std::vector<BasisScore> scores = ScoreBases(full, distant, o);
  ASSERT_EQ(summary.scores.size(), scores.size());
  for (size_t k = 0; k < scores.size(); ++k) {
    EXPECT_EQ(summary.scores[k].eligible, scores[k].eligible) << ext << " " << k;
    EXPECT_EQ(summary.scores[k].loo_rmse, scores[k].loo_rmse) << ext << " " << k;
  }
  FitOptions fixed = o;
  fixed.basis = BasisName(summary.basis);
  Model decoded;
  const FitSummary direct = FitModel(c.images, c.lights, fixed, &decoded);
  ASSERT_EQ(decoded.coeffs.size(), fitted.coeffs.size());
  EXPECT_TRUE(std::equal(decoded.coeffs.begin(), decoded.coeffs.end(), fitted.coeffs.begin())) << ext;
  EXPECT_DOUBLE_EQ(direct.residual_rms, summary.residual_rms);  // Summed in parallel: 4 ulps.
}

TEST(BasisSelection, RecordedJpegCaptureGivesTheScoresAndModelOfAFullDecode) {
  ExpectRecordedCaptureFitsAsDecoded(".jpg", "", 0);
}

TEST(BasisSelection, RecordedPngCaptureGivesTheScoresAndModelOfAFullDecode) {
  ExpectRecordedCaptureFitsAsDecoded(".png", "", 0);
}

TEST(BasisSelection, DecodingTwiceGivesTheSameModel) { ExpectRecordedCaptureFitsAsDecoded(".jpg", "", 0, false); }

TEST(BasisSelection, WithoutAScratchFolderTheFitDecodesAgainAndWarns) {
  ExpectRecordedCaptureFitsAsDecoded(".png", "/nonexistent-ptmkit-scratch", 1);
}

}  // namespace
}  // namespace ptm
