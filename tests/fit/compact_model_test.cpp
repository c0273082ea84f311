// The learned kinds' compact 8-bit form (model/compact_model.h): its renders against the float
// model's within the bound its 8-bit planes allow, the streamed and in-memory writers agreeing,
// an overwrite that replaces the model's images, a failed write that leaves the old model, and
// damaged files refused naming the file.
#include "model/compact_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/base/error.h"
#include "fit/evaluate.h"
#include "fit/fitter.h"
#include "model/compact_internal.h"
#include "model/model_io.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::TempDir;

constexpr int kWidth = 48, kHeight = 40;

// A shiny relief (tests/fit/learned_fit_test.cpp's scene): Lambertian plus a moving highlight.
void ShinyScene(int row, int col, const Eigen::Vector3d& light, float* rgb) {
  const double x = (col - kWidth / 2.0) / kWidth, y = (row - kHeight / 2.0) / kHeight;
  const Eigen::Vector3d n =
      Eigen::Vector3d(0.6 * std::sin(7 * x) * std::cos(5 * y), 0.5 * std::cos(6 * y + 2 * x), 1).normalized();
  const Eigen::Vector3d albedo(0.45 + 0.25 * std::sin(9 * x), 0.4 + 0.2 * std::cos(8 * y), 0.35);
  const Eigen::Vector3d h = (light + Eigen::Vector3d(0, 0, 1)).normalized();
  const double diffuse = std::max(0.0, n.dot(light)), spec = 0.35 * std::pow(std::max(0.0, n.dot(h)), 40);
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<float>(std::min(1.0, albedo[c] * diffuse + spec));
}

json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}
void WriteJson(const fs::path& path, const json& j) { std::ofstream(path) << j.dump(1); }

class CompactModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto all = test::HemisphereLights(56, 12, 88);
    for (size_t i = 0; i < all.size(); ++i) (i % 8 == 3 ? test_lights_ : train_lights_).push_back(all[i]);
    train_ = test::WriteImages(dir_ / "train", kWidth, kHeight, train_lights_, ShinyScene, ".png");
    test_ = test::WriteImages(dir_ / "test", kWidth, kHeight, test_lights_, ShinyScene, ".png");
    FitOptions o;
    o.basis = "rbf", o.quiet = true, o.encoding = Encoding::Srgb("test");
    options_ = o;
    FitModel(train_, train_lights_, o, &fitted_);
  }
  // Renders a damaged copy of the model's JSON and expects an InputError naming `named`.
  void ExpectRefused(const fs::path& json_path, const std::string& named, const std::string& what) {
    try {
      ReadModel(json_path);
      ADD_FAILURE() << what << ": read without complaint";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << what << ": " << e.what();
    }
  }
  TempDir dir_;
  std::vector<Eigen::Vector3d> train_lights_, test_lights_;
  std::vector<fs::path> train_, test_;
  FitOptions options_;
  Model fitted_;
};

// The bound: a plane's byte is within half a step (scale / 510) of its half-float value, which
// is within 2^-11 of the plane's largest magnitude (|bias| + scale) of the float one, so a
// colour is within sum_k |w_ck| (scale_k / 510 + (|bias_k| + scale_k) 2^-11) of the float
// model's (no value is clamped at clip fraction 0; the default's 1e-4 is measured by
// bench/compact_cost.sh and below). Measured on this scene: the largest
// difference is a fraction of the bound (printed), and the held-out PSNR moves by under 0.05 dB.
TEST_F(CompactModelTest, RendersWithinTheQuantisationBound) {
  const fs::path path = dir_ / "out" / "model.json";
  CompactWriteOptions exact;
  exact.clip_fraction = 0;  // The bound below holds without clamping.
  const CompactStats stats = WriteCompactModel(path, fitted_, exact);
  EXPECT_EQ(stats.planes, 27);
  EXPECT_EQ(stats.images, 9);  // Three planes to an image: 27 bytes per pixel before PNG.
  EXPECT_EQ(stats.clamped, 0u);
  const Model compact = ReadModel(path);
  ASSERT_TRUE(compact.Learned());
  EXPECT_EQ(compact.KindName(), "rbf");
  EXPECT_EQ(compact.width, kWidth);
  const json j = ReadJson(path);
  const int k_planes = compact.learned->planes;
  std::vector<float> w(compact.learned->Weights());
  for (const auto* lights : {&train_lights_, &test_lights_})
    for (const Eigen::Vector3d& l : *lights) {
      compact.learned->LightWeights(l, w.data());
      double bound = 0;
      for (int c = 0; c < 3; ++c) {
        double b = 0;
        for (int k = 0; k < k_planes; ++k) {
          const double scale = j["planes"][k]["scale"], bias = j["planes"][k]["bias"];
          b += std::abs(w[c * (k_planes + 1) + k + 1]) * (scale / 510 + (std::abs(bias) + scale) / 2048);
        }
        bound = std::max(bound, b);
      }
      const double diff = test::MaxRenderDifference(fitted_, compact, {l});
      EXPECT_LE(diff, bound + 1e-5);  // 1e-5: the tables' float rounding (the native round trip's).
    }
  const double float_db = ModelPsnr(fitted_, test_, test_lights_), compact_db = ModelPsnr(compact, test_, test_lights_);
  std::printf("held out: float %.3f dB, compact %.3f dB (cost %.3f dB); quantisation ~%.3f levels RMS (estimate)\n",
              float_db, compact_db, float_db - compact_db, stats.rms_levels_estimate);
  EXPECT_LT(float_db - compact_db, 0.5);  // The target for the compact form.
  EXPECT_NE(DescribeFile(path).find("compact 8-bit form"), std::string::npos);
}

// The bilinear kind goes through the compact form too: its grid and tables come back, and it
// renders as the float model within the same kind of bound (the largest plane's step times the
// weights' sum; 1 level, 1/255, is well above it on this scene and far below a wrong grid).
TEST_F(CompactModelTest, BilinearKindRoundTrips) {
  FitOptions o = options_;
  o.basis = "bilinear";
  Model bilinear;
  FitModel(train_, train_lights_, o, &bilinear);
  ASSERT_EQ(bilinear.KindName(), "bilinear");
  const fs::path path = dir_ / "out" / "bilinear.json";
  WriteCompactModel(path, bilinear, CompactWriteOptions{});
  const Model back = ReadModel(path);
  ASSERT_TRUE(back.Learned());
  EXPECT_EQ(back.KindName(), "bilinear");
  EXPECT_EQ(back.learned->grid, bilinear.learned->grid);
  EXPECT_EQ(ReadJson(path)["learned"].count("sigma"), 0u);
  EXPECT_LT(test::MaxRenderDifference(bilinear, back, test_lights_), 1.0 / 255);
}

// The default range is each plane's least-error clamp among its candidates: every plane's
// stored RMS error is at most that of min..max and of a fixed 1e-4 (up to 2%: the choice is
// made on a 4096-bin histogram's estimate, the RMS measured on the values).
TEST_F(CompactModelTest, AutomaticRangeIsNoWorseThanFixedOnes) {
  const CompactStats automatic = WriteCompactModel(dir_ / "auto.json", fitted_, {});
  for (double fixed : {0.0, 1e-4}) {
    CompactWriteOptions o;
    o.clip_fraction = fixed;
    const CompactStats f = WriteCompactModel(dir_ / "fixed.json", fitted_, o);
    ASSERT_EQ(f.plane_rms.size(), automatic.plane_rms.size());
    for (size_t k = 0; k < f.plane_rms.size(); ++k)
      EXPECT_LE(automatic.plane_rms[k], 1.02 * f.plane_rms[k] + 1e-9) << "plane " << k << ", fixed " << fixed;
  }
}

// A fit streamed to a CompactSink writes the model WriteCompactModel writes from memory.
TEST_F(CompactModelTest, StreamedFitMatchesTheInMemoryWriter) {
  CompactSink sink(dir_.path());
  FitToSink(train_, train_lights_, options_, &sink);
  sink.Write(dir_ / "streamed.json", {});
  WriteCompactModel(dir_ / "memory.json", fitted_, {});
  const Model a = ReadModel(dir_ / "streamed.json"), b = ReadModel(dir_ / "memory.json");
  ASSERT_EQ(a.coeffs.size(), b.coeffs.size());
  EXPECT_TRUE(std::equal(a.coeffs.begin(), a.coeffs.end(), b.coeffs.begin()));
  EXPECT_EQ(ReadJson(dir_ / "streamed.json")["planes"], ReadJson(dir_ / "memory.json")["planes"]);
}

// A robust range clamps a few values and counts them; JPEG planes read back as a model too.
TEST_F(CompactModelTest, ClippedRangesAndJpegPlanes) {
  // The default clamps per plane at most 1e-3 of each end (kAutoClipFractions).
  const CompactStats d = WriteCompactModel(dir_ / "default.json", fitted_, {});
  EXPECT_LE(d.clamped, static_cast<uint64_t>(2 * 1.1e-3 * d.values) + 2 * 27);
  EXPECT_LT(ModelPsnr(fitted_, test_, test_lights_) - ModelPsnr(ReadModel(dir_ / "default.json"), test_, test_lights_), 0.5);
  CompactWriteOptions clip;
  clip.clip_fraction = 0.01;
  const CompactStats s = WriteCompactModel(dir_ / "clip.json", fitted_, clip);
  EXPECT_GT(s.clamped, 0u);
  EXPECT_LE(s.clamped, static_cast<uint64_t>(2 * 0.011 * s.values));  // Two ends, bins' rounding.
  EXPECT_EQ(ReadJson(dir_ / "clip.json")["quantisation"]["clamped_values"], s.clamped);
  CompactWriteOptions jpeg;
  jpeg.jpeg_quality = 90;
  const CompactStats sj = WriteCompactModel(dir_ / "jpeg.json", fitted_, jpeg);
  EXPECT_EQ(sj.images, 27);  // One grey image a plane.
  const Model m = ReadModel(dir_ / "jpeg.json");
  const double cost = ModelPsnr(fitted_, test_, test_lights_) - ModelPsnr(m, test_, test_lights_);
  std::printf("JPEG q90 planes: held-out cost %.3f dB, %.2f bytes per pixel\n", cost,
              static_cast<double>(sj.file_bytes) / (kWidth * kHeight));
  EXPECT_LT(cost, 3.0);  // Lossy: only that it is a model of the scene (measured cost printed).
}

// Writing over a model replaces its images (the old ones removed); a write that fails leaves
// the earlier model whole and adds no file.
TEST_F(CompactModelTest, OverwriteReplacesAndFailureLeavesTheOldModel) {
  const fs::path path = dir_ / "m" / "model.json";
  WriteCompactModel(path, fitted_, {});
  Model other = fitted_;
  for (float& v : other.coeffs) v *= 0.5f;
  WriteCompactModel(path, other, {});
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(path.parent_path())) (void)e, ++files;
  EXPECT_EQ(files, 10u);  // The JSON and its 9 images: the first write's are gone.
  const Model read = ReadModel(path);
  EXPECT_LT(test::MaxRenderDifference(read, other, test_lights_), 0.01);
  Model bad = fitted_;
  bad.coeffs[7] = std::nanf("");
  EXPECT_THROW(WriteCompactModel(path, bad, {}), InputError);
  files = 0;
  for (const auto& e : fs::directory_iterator(path.parent_path())) (void)e, ++files;
  EXPECT_EQ(files, 10u);
  EXPECT_EQ(test::MaxRenderDifference(ReadModel(path), read, test_lights_), 0.0);  // The second model, unchanged.
  // A polynomial model has no compact file form here (the web site is ptm publish's).
  EXPECT_THROW(WriteModel(dir_ / "p.json", test::RandomModel(8, 8, Basis::kHsh9, Factoring::kRgb, 1), {}),
               UsageError);
}

// Every kind of damage is refused, naming the JSON or the image at fault.
TEST_F(CompactModelTest, DamagedFilesAreRefusedNamingTheFile) {
  const fs::path good = dir_ / "good.json";
  WriteCompactModel(good, fitted_, {});
  const json j = ReadJson(good);
  const fs::path bad = dir_ / "bad.json";
  auto with = [&](const std::function<void(json&)>& damage) {
    json copy = j;
    damage(copy);
    WriteJson(bad, copy);
    return bad;
  };
  std::ofstream(bad) << "{\"format\": \"ptmkit-compact\", \x01";
  ExpectRefused(bad, "bad.json", "not JSON");
  ExpectRefused(with([](json& c) { c["format"] = "other"; }), "bad.json", "another format");
  ExpectRefused(with([](json& c) { c["format_version"] = 2; }), "bad.json", "a newer version");
  ExpectRefused(with([](json& c) { c.erase("width"); }), "bad.json", "no width");
  ExpectRefused(with([](json& c) { c["width"] = 47; }), "planes_0", "a width the images lack");
  ExpectRefused(with([](json& c) { c["height"] = 1 << 21; }), "bad.json", "a size out of range");
  ExpectRefused(with([](json& c) { c["planes"][3]["scale"] = "x"; }), "bad.json", "a mistyped scale");
  ExpectRefused(with([](json& c) { c["planes"][3]["bias"] = 1e300; }), "bad.json", "a bias out of range");
  ExpectRefused(with([](json& c) { c["planes"].erase(26); }), "bad.json", "a plane missing");
  ExpectRefused(with([](json& c) { c["images"][1]["planes"] = {0, 1, 2}; }), "bad.json", "a plane twice");
  ExpectRefused(with([](json& c) { c["images"][0]["name"] = "../good.planes_0"; }), "bad.json", "a path outside");
  ExpectRefused(with([](json& c) { c["learned"]["interp"].erase(0); }), "bad.json", "a short table");
  ExpectRefused(with([](json& c) { c["learned"]["sigma"] = -1; }), "bad.json", "a table value out of range");
  ExpectRefused(with([](json& c) { c["learned"].erase("lights"); }), "bad.json", "no lights");
  ExpectRefused(with([](json& c) { c["reconstruction"]["linear"]["weights"]["function"] = "basis"; }), "bad.json",
                "a polynomial's reconstruction");
  // The images: named by the JSON, checked by length and hash before they are decoded.
  const fs::path image = dir_ / (j["images"][2]["name"].get<std::string>() + ".png");
  const std::string bytes = [&] {
    std::ifstream in(image, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  WriteJson(bad, j);
  std::ofstream(image, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  ExpectRefused(bad, image.filename().string(), "a truncated image");
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x5a;
  std::ofstream(image, std::ios::binary) << flipped;
  ExpectRefused(bad, image.filename().string(), "a damaged image");
  // A well-formed image of the wrong size, its length and hash updated to match.
  std::vector<uchar> small;
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(9)), small);
  std::ofstream(image, std::ios::binary).write(reinterpret_cast<const char*>(small.data()), small.size());
  ExpectRefused(with([&](json& c) {
                  c["images"][2]["bytes"] = small.size();
                  c["images"][2]["fnv1a64"] = internal::Hex64(internal::Fnv1a64(small.data(), small.size()));
                }),
                image.filename().string(), "an image of the wrong size");
  fs::remove(image);
  ExpectRefused(bad, image.filename().string(), "a missing image");
  EXPECT_THROW(ReadModelShape(dir_ / "absent.json"), InputError);
}

}  // namespace
}  // namespace ptm
