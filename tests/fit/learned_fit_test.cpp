// The learned kinds `rbf` and `bilinear` (model/learned.h, fit/learned_fit.h): reconstruction of a simulated
// shiny scene at its training lights and at held-out lights (re-rendered intensities against
// the scene's own renders), the hull limit, the stratified folds, the native file's round trip
// and its refusal of damaged tables.
#include "fit/learned_fit.h"

#include <ImathBox.h>
#include <ImfChannelList.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "capture/base/error.h"
#include "fit/evaluate.h"
#include "model/exr_sink.h"
#include "model/model_io.h"
#include "render/cpu_render.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
using test::TempDir;

constexpr int kWidth = 48, kHeight = 40;

// A shiny relief: per-pixel normal (a sum of bumps) and albedo, Lambertian plus a Blinn-Phong
// highlight (exponent 40) that moves across the surface with the light, in code values.
void ShinyScene(int row, int col, const Eigen::Vector3d& light, float* rgb) {
  const double x = (col - kWidth / 2.0) / kWidth, y = (row - kHeight / 2.0) / kHeight;
  const Eigen::Vector3d n =
      Eigen::Vector3d(0.6 * std::sin(7 * x) * std::cos(5 * y), 0.5 * std::cos(6 * y + 2 * x), 1)
          .normalized();
  const Eigen::Vector3d albedo(0.45 + 0.25 * std::sin(9 * x), 0.4 + 0.2 * std::cos(8 * y), 0.35);
  const Eigen::Vector3d h = (light + Eigen::Vector3d(0, 0, 1)).normalized();
  const double diffuse = std::max(0.0, n.dot(light)),
               spec = 0.35 * std::pow(std::max(0.0, n.dot(h)), 40);
  for (int c = 0; c < 3; ++c)
    rgb[c] = static_cast<float>(std::min(1.0, albedo[c] * diffuse + spec));
}

struct Split {
  std::vector<Eigen::Vector3d> train, test;
};
Split Lights() {  // 56 lights, every 8th held out (the real captures' protocol).
  Split s;
  const auto all = test::HemisphereLights(56, 12, 88);
  for (size_t i = 0; i < all.size(); ++i) (i % 8 == 3 ? s.test : s.train).push_back(all[i]);
  return s;
}

FitOptions Options(const std::string& basis) {
  FitOptions o;
  o.basis = basis;
  o.quiet = true;
  o.encoding = Encoding::Srgb("test");  // Code values, the default fit space.
  return o;
}

class LearnedFitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    split_ = Lights();
    train_ = test::WriteImages(dir_ / "train", kWidth, kHeight, split_.train, ShinyScene, ".png");
    test_ = test::WriteImages(dir_ / "test", kWidth, kHeight, split_.test, ShinyScene, ".png");
  }
  TempDir dir_;
  Split split_;
  std::vector<std::filesystem::path> train_, test_;
};

// 8-bit photographs of a shiny scene. Measured: 46.7 dB at the training lights (the ridge
// smooths them), 34.9 dB at held-out lights against 29.0 for HSH-16. The bounds leave ~3 dB for
// other compilers' rounding and catch a broken interpolator or projection (which read < 25 dB);
// the kind must beat HSH-16 at lights it never saw by 3 dB: a highlight that moves between the
// lights is the reason for the kind.
TEST_F(LearnedFitTest, ReconstructsTrainingAndHeldOutLights) {
  Model rbf, hsh16;
  const FitSummary s = FitModel(train_, split_.train, Options("rbf"), &rbf);
  FitModel(train_, split_.train, Options("hsh16"), &hsh16);
  ASSERT_TRUE(rbf.Learned());
  EXPECT_EQ(s.kind, "rbf");
  EXPECT_EQ(rbf.Terms(), 27);
  EXPECT_EQ(rbf.FloatsPerPixel(), 27u);
  const double at_training = ModelPsnr(rbf, train_, split_.train);
  const double held_out = ModelPsnr(rbf, test_, split_.test),
               hsh_held_out = ModelPsnr(hsh16, test_, split_.test);
  std::printf(
      "rbf: training %.2f dB, held out %.2f dB (cv %.2f, sigma %.2f ridge %g); hsh16 held out %.2f "
      "dB\n",
      at_training, held_out, s.learned_cv_psnr, s.learned_sigma, s.learned_ridge, hsh_held_out);
  EXPECT_GT(at_training, 40.0);
  EXPECT_GT(held_out, 32.0);
  EXPECT_GT(held_out, hsh_held_out + 3.0) << "hsh16 " << hsh_held_out;
  // The fit's own residual at its lights agrees with the re-rendered PSNR: rms under 2 levels.
  EXPECT_LT(s.residual_rms * 255, 2.0);
}

// `ptm fit --holdout k` of a learned kind refits that kind without k lights and measures them
// (it was skipped): on the shiny scene it measured 37.9 dB against HSH-16's 30.5 at the same 6
// lights. The bounds are those of the held-out test above (32 dB; a broken refit reads < 25)
// and a margin over HSH-16 of 2 dB, under the 7.4 measured, as the kind's reason to exist.
TEST_F(LearnedFitTest, LeaveOutCheckRefitsTheLearnedKind) {
  const HoldoutResult rbf = LeaveOutCheck(train_, split_.train, Options("rbf"), "rbf", 6);
  const HoldoutResult hsh = LeaveOutCheck(train_, split_.train, Options("hsh16"), "hsh16", 6);
  EXPECT_EQ(rbf.held_out.size(), 6u);
  EXPECT_GT(rbf.psnr_db, 32.0);
  std::printf("leave-6-out: rbf %.2f dB, hsh16 %.2f dB\n", rbf.psnr_db, hsh.psnr_db);
  EXPECT_GT(rbf.psnr_db, hsh.psnr_db + 2.0) << "hsh16 " << hsh.psnr_db;
}

// The bilinear kind on the same photographs. Measured: 47.2 dB at the training lights, 30.1 dB
// held out (grid 16, smoothness 0.001; rbf 34.9, HSH-16 29.0): on this sharp highlight the
// grid's piecewise-bilinear blend between the lights follows it less well than the Gaussians.
// Bounds 2-3 dB below the measurement (a broken grid or projection reads < 25 dB), and it must
// still beat HSH-16 at lights it never saw (measured by 1.1 dB).
TEST_F(LearnedFitTest, BilinearReconstructsHeldOutLights) {
  Model bilinear, hsh16;
  const FitSummary s = FitModel(train_, split_.train, Options("bilinear"), &bilinear);
  FitModel(train_, split_.train, Options("hsh16"), &hsh16);
  ASSERT_TRUE(bilinear.Learned());
  EXPECT_EQ(s.kind, "bilinear");
  EXPECT_EQ(bilinear.Terms(), 27);
  EXPECT_GE(s.learned_grid, 2);
  const double at_training = ModelPsnr(bilinear, train_, split_.train);
  const double held_out = ModelPsnr(bilinear, test_, split_.test),
               hsh_held_out = ModelPsnr(hsh16, test_, split_.test);
  std::printf("bilinear: training %.2f dB, held out %.2f dB (cv %.2f, grid %d smoothness %g); "
              "hsh16 held out %.2f dB\n",
              at_training, held_out, s.learned_cv_psnr, s.learned_grid, s.learned_ridge,
              hsh_held_out);
  EXPECT_GT(at_training, 44.0);
  EXPECT_GT(held_out, 28.0);
  EXPECT_GT(held_out, hsh_held_out) << "hsh16 " << hsh_held_out;
}

// auto among every kind: on the shiny scene the learned kind scores best on the stratified
// folds and is chosen, with every candidate's score reported; without allow_learned (a .ptm or
// .rti output) the choice stays polynomial.
TEST_F(LearnedFitTest, AutoChoosesAmongEveryKind) {
  FitOptions o = Options("auto");
  o.allow_learned = true;
  Model chosen;
  const FitSummary s = FitModel(train_, split_.train, o, &chosen);
  // Both learned kinds, then the four polynomial bases; the chosen kind is the best of all.
  ASSERT_EQ(s.kind_scores.size(), 6u);
  EXPECT_EQ(s.kind_scores[0].kind, "rbf");
  EXPECT_EQ(s.kind_scores[1].kind, "bilinear");
  const KindScore& best = *std::max_element(
      s.kind_scores.begin(), s.kind_scores.end(),
      [](const KindScore& a, const KindScore& b) { return a.folded_psnr_db < b.folded_psnr_db; });
  EXPECT_EQ(s.Kind(), best.kind);
  EXPECT_TRUE(IsLearnedKind(s.Kind()));
  for (const KindScore& k : s.kind_scores) {
    Basis b = Basis::kPtm;
    EXPECT_TRUE(IsLearnedKind(k.kind) || ParseBasis(k.kind, &b)) << k.kind;
    EXPECT_EQ(k.floats_per_pixel, IsLearnedKind(k.kind) ? 27 : 3 * BasisTerms(b)) << k.kind;
    EXPECT_GE(k.seconds, 0.0);
    // The race: a kind is scored on the first partition or on all of them.
    EXPECT_TRUE(k.partitions == 1 || k.partitions == kPartitions) << k.kind;
  }
  // The winner led or was near the lead on the first partition: it was raced.
  EXPECT_EQ(best.partitions, kPartitions);
  EXPECT_GT(ModelPsnr(chosen, test_, split_.test), 32.0);  // As --basis rbf above.
  o.allow_learned = false;
  const FitSummary p = FitModel(train_, split_.train, o, &chosen);
  EXPECT_TRUE(p.kind.empty());
  EXPECT_FALSE(chosen.Learned());
}

// Lights far outside the capture's hull are pulled back to 0.2 rad outside it: renders there
// stay in range instead of following the trend's extrapolation.
TEST_F(LearnedFitTest, LightsOutsideTheHullAreLimited) {
  Model rbf;
  FitModel(train_, split_.train, Options("rbf"), &rbf);
  const std::vector<Eigen::Vector2d>& hull = rbf.learned->hull;
  ASSERT_GE(hull.size(), 3u);
  const Eigen::Vector3d grazing = Eigen::Vector3d(1, 0.2, 0.01).normalized();
  const Eigen::Vector3d limited = HullLimit(hull, grazing, kLearnedHullLimitRad);
  EXPECT_GT(limited.z(), grazing.z());  // Moved toward the lights.
  EXPECT_NEAR(limited.norm(), 1.0, 1e-9);
  const Eigen::Vector3d overhead(0, 0, 1);
  EXPECT_EQ(HullLimit(hull, overhead, kLearnedHullLimitRad), overhead);  // Inside: unchanged.
  // What `ptm render` warns of: the grazing light lies beyond the limit (the lights reach 12
  // degrees of elevation, it is at 0.6: over 0.2 rad), the overhead light inside (0).
  EXPECT_GT(HullDistance(hull, grazing), kLearnedHullLimitRad);
  EXPECT_EQ(HullDistance(hull, overhead), 0.0);
  EXPECT_NEAR(HullDistance(hull, limited), kLearnedHullLimitRad, 1e-6);  // Pulled back to it.
  RenderOptions ro;
  ro.light_in_object = grazing;
  const cv::Mat out = RenderModel(rbf, ro);
  double lo, hi;
  cv::minMaxLoc(out.reshape(1), &lo, &hi);
  EXPECT_GT(lo, -0.25);
  EXPECT_LT(hi, 1.25);
}

// The bilinear grid far outside the lights' hull: at grazing and below-horizon lights (pulled
// back to the hull, then clamped to the grid) every render is finite and within the range of
// the renders at the training lights widened by a quarter of full scale, as rbf's above.
TEST_F(LearnedFitTest, BilinearLightsFarOutsideTheHullStayBounded) {
  Model bilinear;
  FitModel(train_, split_.train, Options("bilinear"), &bilinear);
  ASSERT_GE(bilinear.learned->hull.size(), 3u);
  for (const Eigen::Vector3d& light :
       {Eigen::Vector3d(1, 0.2, 0.01), Eigen::Vector3d(-0.3, -1, 0), Eigen::Vector3d(0.3, 0.1, -0.9),
        Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.7, 0.7, 0.02)}) {
    RenderOptions ro;
    ro.light_in_object = light.normalized();
    const cv::Mat out = RenderModel(bilinear, ro);
    EXPECT_TRUE(cv::checkRange(out)) << light.transpose();
    double lo, hi;
    cv::minMaxLoc(out.reshape(1), &lo, &hi);
    EXPECT_GT(lo, -0.25) << light.transpose();
    EXPECT_LT(hi, 1.25) << light.transpose();
  }
}

// auto's polynomial candidates are scored as they are fitted: samples clipped at full scale are
// censored. Photographs of an HSH-9 response that clips: the censored folds predict the
// held-out lights better than a plain least-squares fit through the clipped values (measured
// 50.3 against 37.2 dB; the bound is 1 dB) (the specular_clip scene, where this keeps auto at
// HSH-16: bench/learned_samples.sh).
TEST(PolynomialFoldedPsnr, CensorsClippedSamplesAsTheFitDoes) {
  const auto lights = test::HemisphereLights(40, 15, 85);
  SampleSet samples;
  samples.Choose(20, 20, 400, 3, static_cast<int>(lights.size()));
  for (size_t s = 0; s < samples.pixels.size(); ++s)
    for (size_t i = 0; i < lights.size(); ++i) {
      double w[kMaxTerms];
      EvalBasis(Basis::kHsh9, lights[i], w);
      for (int c = 0; c < 3; ++c) {
        double v = 0.5;
        for (int k = 1; k < 9; ++k) v += 0.25 * std::sin(1.7 * k + 0.3 * s + c) * w[k];
        samples.values[(s * lights.size() + i) * 3 + c] =
            static_cast<float>(std::min(1.0, 1.2 * v));
      }
    }
  const std::vector<int> folds = StratifiedFolds(lights, 8);
  const double plain = PolynomialFoldedPsnr(samples, lights, folds, Basis::kHsh9, 0);
  const double censored = PolynomialFoldedPsnr(samples, lights, folds, Basis::kHsh9, 3);
  std::printf("hsh9 folded: censored %.2f dB, plain %.2f dB\n", censored, plain);
  EXPECT_GT(censored, plain + 1.0) << "plain " << plain;
}

// Every fold gets its share of the outermost lights (those extrapolated when held out).
TEST(StratifiedFolds, SpreadOuterLightsOverFolds) {
  const auto lights = test::HemisphereLights(48, 10, 85);
  const std::vector<int> folds = StratifiedFolds(lights, 8);
  std::vector<int> size(8, 0), outer(8, 0);
  for (size_t i = 0; i < lights.size(); ++i) {
    ++size[folds[i]];
    outer[folds[i]] += lights[i].z() < std::sin(25 * M_PI / 180);
  }
  for (int f = 0; f < 8; ++f) {
    EXPECT_EQ(size[f], 6);
    EXPECT_GE(outer[f], 1) << "fold " << f;
  }
}

// auto's other partitions of the lights into folds (the race of near kinds): each keeps the
// first's stratification (6 lights a fold, every fold its share of the outermost), and no two
// group the lights alike, so their scores average different held-out sets.
TEST(StratifiedFolds, PartitionsStayStratifiedAndDiffer) {
  const auto lights = test::HemisphereLights(48, 10, 85);
  std::vector<std::vector<int>> parts;
  for (int p = 0; p < 8; ++p) {
    parts.push_back(StratifiedFolds(lights, 8, p));
    std::vector<int> size(8, 0), outer(8, 0);
    for (size_t i = 0; i < lights.size(); ++i) {
      ++size[parts[p][i]];
      outer[parts[p][i]] += lights[i].z() < std::sin(25 * M_PI / 180);
    }
    for (int f = 0; f < 8; ++f) {
      EXPECT_EQ(size[f], 6) << "partition " << p;
      EXPECT_GE(outer[f], 1) << "partition " << p << " fold " << f;
    }
  }
  EXPECT_EQ(parts[0], StratifiedFolds(lights, 8));
  // Two partitions group alike when every pair of lights shares a fold in both or in neither.
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b) {
      int disagree = 0;
      for (size_t i = 0; i < lights.size(); ++i)
        for (size_t j = i + 1; j < lights.size(); ++j)
          disagree += (parts[a][i] == parts[a][j]) != (parts[b][i] == parts[b][j]);
      EXPECT_GT(disagree, 0) << a << " " << b;
    }
}

// The native file holds the learned tables: read back, every render equals the fitted model's.
TEST_F(LearnedFitTest, NativeRoundTripRendersTheSame) {
  for (const char* kind : kLearnedKinds) {
    SCOPED_TRACE(kind);
    Model fitted;
    FitModel(train_, split_.train, Options(kind), &fitted);
    const auto path = dir_ / (std::string(kind) + ".exr");
    {
      ExrSink sink(path);
      FitToSink(train_, split_.train, Options(kind), &sink);
      sink.Finish();
    }
    const Model read = ReadModel(path);
    ASSERT_TRUE(read.Learned());
    EXPECT_EQ(read.learned->kind, kind);
    EXPECT_EQ(read.learned->planes, fitted.learned->planes);
    EXPECT_EQ(read.learned->sigma, fitted.learned->sigma);
    EXPECT_EQ(read.learned->grid, fitted.learned->grid);
    // Lights are stored as float: weights agree to float rounding of the features.
    EXPECT_LT(test::MaxRenderDifference(fitted, read, split_.test), 1e-4);
    EXPECT_EQ(ReadModelShape(path).KindName(), kind);
    // Only bilinear writes the grid: an rbf file's attributes are those it had before.
    Imf::InputFile in(path.c_str());
    EXPECT_EQ(in.header().findTypedAttribute<Imf::IntAttribute>("ptmkit.learned.grid") != nullptr,
              std::string(kind) == "bilinear");
  }
}

// A learned model goes to .exr only; .ptm and .rti are refused as usage errors.
TEST_F(LearnedFitTest, PolynomialFormatsAreRefused) {
  Model fitted;
  FitModel(train_, split_.train, Options("rbf"), &fitted);
  EXPECT_THROW(WriteModel(dir_ / "x.ptm", fitted, {}), UsageError);
  EXPECT_THROW(WriteModel(dir_ / "x.rti", fitted, {}), UsageError);
}

// Derived modes read the luminance PTM the tables map each pixel to (the least-squares PTM of
// the model's channel-mean reconstruction at the training lights): its normals agree with a
// PTM fit's of the same photographs (median under 1 degree; the research measured 0.06-0.08 on
// the real captures), and gain and specular renders are finite.
TEST_F(LearnedFitTest, DerivedModesFollowALuminancePtm) {
  Model rbf, ptm;
  FitModel(train_, split_.train, Options("rbf"), &rbf);
  FitModel(train_, split_.train, Options("ptm"), &ptm);
  RenderOptions ro;
  ro.mode = RenderMode::kNormals;
  const cv::Mat a = RenderModel(rbf, ro), b = RenderModel(ptm, ro);
  std::vector<double> angles;
  for (int r = 0; r < a.rows; ++r)
    for (int c = 0; c < a.cols; ++c) {
      const cv::Vec3f u = a.at<cv::Vec3f>(r, c) * 2 - cv::Vec3f(1, 1, 1),
                      v = b.at<cv::Vec3f>(r, c) * 2 - cv::Vec3f(1, 1, 1);
      angles.push_back(std::acos(std::clamp(static_cast<double>(u.dot(v)), -1.0, 1.0)) * 180 /
                       M_PI);
    }
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  EXPECT_LT(angles[angles.size() / 2], 1.0);
  for (RenderMode mode : {RenderMode::kDiffuseGain, RenderMode::kSpecular}) {
    ro.mode = mode;
    ro.light_in_object = Eigen::Vector3d(0.3, 0.2, 0.9);
    EXPECT_TRUE(cv::checkRange(RenderModel(rbf, ro))) << RenderModeName(mode);
  }
}

// Rewrites a native model with one learned attribute changed.
void Damage(const std::filesystem::path& from, const std::filesystem::path& to,
            const std::function<void(Imf::Header*)>& change) {
  Imf::InputFile in(from.c_str());
  Imf::Header h = in.header();
  change(&h);
  const Imath::Box2i dw = h.dataWindow();
  const int w = dw.max.x - dw.min.x + 1, ht = dw.max.y - dw.min.y + 1;
  Imf::FrameBuffer fb;
  std::vector<std::vector<float>> planes;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
    planes.emplace_back(static_cast<size_t>(w) * ht);
  int i = 0;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it, ++i)
    fb.insert(it.name(), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[i].data()),
                                    sizeof(float), sizeof(float) * w));
  in.setFrameBuffer(fb);
  in.readPixels(dw.min.y, dw.max.y);
  Imf::OutputFile out(to.c_str(), h);
  out.setFrameBuffer(fb);
  out.writePixels(ht);
}

// Each damaged copy of `good` is refused by ReadModel, naming the copy.
using Damages = std::vector<std::pair<std::string, std::function<void(Imf::Header*)>>>;
void ExpectRefused(const std::filesystem::path& good, const Damages& damages);

TEST_F(LearnedFitTest, DamagedTablesAreRefusedNamingTheFile) {
  const auto good = dir_ / "good.exr";
  {
    ExrSink sink(good);
    FitToSink(train_, split_.train, Options("rbf"), &sink);
    sink.Finish();
  }
  const Damages damages = {
      {"truncated interpolation table",
       [](Imf::Header* h) {
         auto& v = h->typedAttribute<Imf::FloatVectorAttribute>("ptmkit.learned.interp").value();
         v.resize(v.size() - 1);
       }},
      {"non-finite mean",
       [](Imf::Header* h) {
         h->typedAttribute<Imf::FloatVectorAttribute>("ptmkit.learned.mean").value()[2] = NAN;
       }},
      {"plane count beyond the channels",
       [](Imf::Header* h) {
         h->typedAttribute<Imf::IntAttribute>("ptmkit.learned.planes").value() = 40;
       }},
      {"plane count zero",
       [](Imf::Header* h) {
         h->typedAttribute<Imf::IntAttribute>("ptmkit.learned.planes").value() = 0;
       }},
      {"missing luminance map", [](Imf::Header* h) { h->erase("ptmkit.learned.luminance_ptm"); }},
      {"lights not unit",
       [](Imf::Header* h) {
         h->typedAttribute<Imf::FloatVectorAttribute>("ptmkit.learned.lights").value()[0] = 3;
       }},
  };
  ExpectRefused(good, damages);
}

// A bilinear model's grid attribute, damaged or missing, or its kernel swapped for rbf's, is
// refused naming the file (the interpolation table no longer matches G^2 nodes).
TEST_F(LearnedFitTest, DamagedGridIsRefusedNamingTheFile) {
  const auto good = dir_ / "good bilinear.exr";
  {
    ExrSink sink(good);
    FitToSink(train_, split_.train, Options("bilinear"), &sink);
    sink.Finish();
  }
  ASSERT_NO_THROW(ReadModel(good));
  auto grid = [](int value) {
    return [value](Imf::Header* h) {
      h->typedAttribute<Imf::IntAttribute>("ptmkit.learned.grid").value() = value;
    };
  };
  ExpectRefused(good, {
      {"grid one larger", [](Imf::Header* h) {
         ++h->typedAttribute<Imf::IntAttribute>("ptmkit.learned.grid").value();
       }},
      {"grid one", grid(1)},
      {"grid negative", grid(-5)},
      {"grid huge", grid(1 << 20)},
      {"grid missing", [](Imf::Header* h) { h->erase("ptmkit.learned.grid"); }},
      {"kernel of rbf", [](Imf::Header* h) {
         h->typedAttribute<Imf::StringAttribute>("ptmkit.learned.kernel").value() = "gaussian-angle";
       }},
  });
}

void ExpectRefused(const std::filesystem::path& good, const Damages& damages) {
  for (const auto& [what, change] : damages) {
    const auto bad = good.parent_path() / ("bad " + what + ".exr");
    Damage(good, bad, change);
    try {
      ReadModel(bad);
      ADD_FAILURE() << what << ": read without complaint";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos)
          << what << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace ptm
