// The compact form and its tiles, without a browser: the layout of every model kind, the Deep
// Zoom geometry, and the site's level-0 tiles read back and recombined as model.json says
// (the viewer's formulas, EvalCompactDefault) against the float model.
#include <ImfOutputFile.h>
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "model/model_io.h"
#include "model/model_rows.h"
#include "model/native_exr.h"
#include "publish/compact.h"
#include "publish/dzi.h"
#include "publish/planes.h"
#include "publish/site.h"
#include "tests/render/gl_test_models.h"
#include "tests/support/test_support.h"

namespace ptm::publish {
namespace {
namespace fs = std::filesystem;
using test::GlModelKind;

std::vector<GlModelKind> EveryKind() {
  std::vector<GlModelKind> kinds;
  for (Basis b : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16}) {
    for (Factoring f :
         {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane})
      kinds.push_back({b, f, 3});
    kinds.push_back({b, Factoring::kRgb, 1});
  }
  return kinds;
}

TEST(Layout, EveryKindHasItsPlanesThreeToAnImage) {
  for (const GlModelKind& kind : EveryKind()) {
    SCOPED_TRACE(kind.Name());
    const Model m = test::GlTestModel(kind, 8, 6, 1);
    const CompactLayout layout = LayoutFor(m, "m.exr", false, "jpg");
    const size_t chroma = kind.factoring == Factoring::kRgb ? 0 : 3;
    EXPECT_EQ(layout.planes.size(), m.FloatsPerPixel() + chroma + 6);  // + the normal, 16 bits.
    EXPECT_EQ(layout.images.size(), (m.FloatsPerPixel() + chroma + 2) / 3 + 2);  // Normals alone.
    const CompactImage& normals = layout.images[layout.images.size() - 2];
    EXPECT_EQ(normals.name, "normals");
    EXPECT_EQ(normals.low_image, static_cast<int>(layout.images.size()) - 1);
    EXPECT_EQ(layout.planes[layout.normal_planes[0]].low, layout.images.back().planes[0]);
    EXPECT_EQ(layout.basis_entries.size(), m.FloatsPerPixel());
    for (const CompactImage& i : layout.images) EXPECT_LE(i.planes.size(), 3u);
    const nlohmann::json j = CompactJson(layout, {});
    EXPECT_EQ(j["format"], "ptmkit-compact");
    EXPECT_EQ(j["format_version"], kCompactFormatVersion);
    EXPECT_EQ(j["reconstruction"]["linear"]["weights"]["function"], "basis");
  }
  const CompactLayout with = LayoutFor(test::GlTestModel({}, 4, 4, 1), "m", true, "jpg");
  ASSERT_GE(with.coverage_plane, 0);
  EXPECT_EQ(with.images.back().format, "png") << "coverage travels lossless, alone";
  EXPECT_EQ(with.images.back().planes, std::vector<int>{with.coverage_plane});
}

TEST(Layout, LinearLightModelsAreSrgbEncodedForDisplay) {
  Model m = test::GlTestModel({}, 4, 4, 1);
  EXPECT_EQ(LayoutFor(m, "m", false, "jpg").display_transfer, "none");
  m.linear_light = true;
  EXPECT_EQ(LayoutFor(m, "m", false, "jpg").display_transfer, "srgb");
  EXPECT_NEAR(DisplayTransfer("srgb", 0.5f), 0.7354f, 1e-4);
  EXPECT_NEAR(DisplayTransfer("gamma 2.2", 0.5f), std::pow(0.5f, 1 / 2.2f), 1e-6);
  EXPECT_EQ(DisplayTransfer("none", 1.5f), 1.0f) << "clamped first";
}

TEST(Layout, ObjectFrameOnly) {
  Model m = test::GlTestModel({}, 4, 4, 1);
  m.light_frame = "camera";
  EXPECT_THROW(LayoutFor(m, "m", false, "jpg"), InputError);
}

TEST(Dzi, GeometryFollowsDeepZoom) {
  const DziGeometry g{400, 300, 254, 1};
  EXPECT_EQ(g.MaxLevel(), 9);  // 2^9 = 512 >= 400.
  EXPECT_EQ(g.LevelSize(9), cv::Size(400, 300));
  EXPECT_EQ(g.LevelSize(8), cv::Size(200, 150));
  EXPECT_EQ(g.LevelSize(0), cv::Size(1, 1));
  EXPECT_EQ(g.Columns(9), 2);
  EXPECT_EQ(g.TileRect(9, 0, 0), cv::Rect(0, 0, 255, 255));
  EXPECT_EQ(g.TileRect(9, 1, 1), cv::Rect(253, 253, 147, 47));
  const DziGeometry odd{5, 3, 254, 1};
  EXPECT_EQ(odd.MaxLevel(), 3);
  EXPECT_EQ(odd.LevelSize(2), cv::Size(3, 2));
}

TEST(Dzi, HalvingAveragesWhatExists) {
  cv::Mat m(3, 3, CV_8UC1);
  const unsigned char v[9] = {0, 10, 100, 20, 30, 200, 7, 9, 50};
  std::memcpy(m.data, v, 9);
  const cv::Mat h = HalveImage(m);
  ASSERT_EQ(h.size(), cv::Size(2, 2));
  EXPECT_EQ(h.at<unsigned char>(0, 0), 15);   // (0 + 10 + 20 + 30) / 4.
  EXPECT_EQ(h.at<unsigned char>(0, 1), 150);  // (100 + 200) / 2.
  EXPECT_EQ(h.at<unsigned char>(1, 0), 8);    // (7 + 9) / 2.
  EXPECT_EQ(h.at<unsigned char>(1, 1), 50);
}

// Reads the full-size level of every image back and recombines them as the viewer does.
cv::Mat ReadBackDefault(const fs::path& site, const CompactLayout& layout,
                        const Eigen::Vector3d& light, const std::string& ext) {
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(site / "model.json"));
  CompactLayout read = layout;
  for (size_t p = 0; p < read.planes.size(); ++p)
    read.planes[p].scale = j["planes"][p]["scale"], read.planes[p].bias = j["planes"][p]["bias"];
  const int level = j["tiles"]["levels"].get<int>() - 1;
  std::vector<cv::Mat> images;
  for (const CompactImage& image : layout.images) {
    cv::Mat full(layout.height, layout.width, CV_8UC3);
    for (int r = 0; r * 254 < layout.height; ++r)
      for (int c = 0; c * 254 < layout.width; ++c) {
        const fs::path tile = site / (image.name + "_files") / std::to_string(level) /
                              (std::to_string(c) + "_" + std::to_string(r) + "." +
                               (image.format == "png" ? "png" : ext));
        cv::Mat t = cv::imread(tile.string(), cv::IMREAD_COLOR);
        EXPECT_FALSE(t.empty()) << tile;
        cv::cvtColor(t, t, cv::COLOR_BGR2RGB);
        const int x0 = c == 0 ? 0 : 1, y0 = r == 0 ? 0 : 1;  // The overlap.
        const cv::Rect core(c * 254, r * 254, std::min(254, layout.width - c * 254),
                            std::min(254, layout.height - r * 254));
        t(cv::Rect(x0, y0, core.width, core.height)).copyTo(full(core));
      }
    images.push_back(full);
  }
  float w[kMaxTerms];
  EvalBasis(layout.basis, light, w);
  cv::Mat out(layout.height, layout.width, CV_32FC3, cv::Scalar::all(0));
  std::vector<float> values(read.planes.size());
  for (int y = 0; y < layout.height; ++y)
    for (int x = 0; x < layout.width; ++x) {
      for (size_t i = 0; i < images.size(); ++i)
        for (size_t k = 0; k < read.images[i].planes.size(); ++k)
          values[read.images[i].planes[k]] =
              Dequantise(read.planes[read.images[i].planes[k]], images[i].at<cv::Vec3b>(y, x)[k]);
      EvalCompactDefault(read, values.data(), w, out.ptr<float>(y) + 3 * x);
    }
  return out;
}

TEST(Site, PngTilesRecombineToTheFloatModelWithinTheQuantisationStep) {
  for (const GlModelKind& kind : {GlModelKind{Basis::kHsh9, Factoring::kRgb, 3},
                                  GlModelKind{Basis::kPtm, Factoring::kMalzbender, 3},
                                  GlModelKind{Basis::kHsh4, Factoring::kPlane, 3}}) {
    SCOPED_TRACE(kind.Name());
    const Model m = test::GlTestModel(kind, 300, 270, 3);
    test::TempDir dir;
    PublishOptions o;
    o.tile_format = "png";
    o.quiet = true;
    o.clip_fraction = 0;  // Every value inside its plane's range: the bound holds everywhere.
    const PublishSummary s = PublishModel(m, "m.exr", dir / "site", o);
    for (const char* f : {"index.html", "ptmkit-gl.js", "ptmkit-viewer.js", "ptmkit-viewer.css",
                          "model.json", "README.txt", "planes_0.dzi"})
      EXPECT_TRUE(fs::is_regular_file(dir / "site" / f)) << f;
    const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 0.8).normalized();
    const cv::Mat shown = ReadBackDefault(dir / "site", s.layout, light, "png");
    float w[kMaxTerms];
    EvalBasis(m.basis, light, w);
    // Each plane is off by at most half a step, scale / 510; a colour by the sum of those
    // times |w| (and for factored models, the chroma's step times |L| on top: bounded by 0.01).
    double bound = 1e-5;
    for (const BasisEntry& e : s.layout.basis_entries)
      if (e.output == 0) bound += std::abs(w[e.term]) * s.layout.planes[e.plane].scale / 510.0;
    if (kind.factoring != Factoring::kRgb) bound = 2 * bound + 0.01;
    double worst = 0;
    for (size_t p = 0; p < m.Pixels(); ++p) {
      float exact[3];
      EvalPixel(m, p, w, exact);
      const float* got = shown.ptr<float>(0) + 3 * p;
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, static_cast<double>(std::abs(got[c] - exact[c])));
    }
    EXPECT_LE(worst, bound);
    EXPECT_GT(s.tiles.fidelity.psnr_db, 40.0);
  }
}

TEST(Site, JpegTilesAreMeasuredAndWithinTheViewerBounds) {
  const Model m = test::GlTestModel({Basis::kHsh9, Factoring::kRgb, 3}, 300, 200, 5, 0.05f);
  test::TempDir dir;
  PublishOptions o;
  o.quiet = true;
  const PublishSummary s = PublishModel(m, "m.exr", dir / "site", o);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "site" / "model.json"));
  const nlohmann::json& f = j["metadata"]["fidelity"];
  EXPECT_GT(f["samples"].get<long>(), 0);
  EXPECT_LE(f["mean_levels"].get<double>(), 2.0);
  EXPECT_LE(f["p99_levels"].get<double>(), 6.0);
  EXPECT_EQ(s.tiles.fidelity.samples, f["samples"].get<long>());
}

TEST(Site, AModelWhosePlanesDoNotFitEightBitsIsRefusedAndNothingWritten) {
  Model m = test::GlTestModel({Basis::kHsh9, Factoring::kRgb, 3}, 100, 80, 5);
  m.coeffs[0] = 500.0f;  // One wild coefficient stretches its plane's range 1600-fold.
  test::TempDir dir;
  PublishOptions o;
  o.quiet = true;
  try {
    PublishModel(m, "wild.exr", dir / "site", o);
    FAIL() << "no refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wild.exr"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("levels off"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "site"));
  EXPECT_TRUE(fs::is_empty(dir.path())) << "the temporary folder is gone too";
}

// A few wild pixels (a fit gone astray in a shadow) are clipped out of their plane's range
// instead of coarsening every other pixel's steps.
TEST(Site, AFewOutliersDoNotCoarsenThePlanes) {
  Model m = test::GlTestModel({Basis::kHsh9, Factoring::kRgb, 3}, 400, 300, 5, 0.05f);
  for (int i = 0; i < 3; ++i) m.coeffs[(i * 40000 + 17) * m.FloatsPerPixel() + 4] = 400.0f;
  test::TempDir dir;
  PublishOptions o;
  o.quiet = true;
  o.tile_format = "png";
  const PublishSummary clipped = PublishModel(m, "m.exr", dir / "a", o);
  EXPECT_LT(clipped.layout.planes[4].scale, 1.0) << "the outliers set the range";
  o.clip_fraction = 0;
  EXPECT_THROW(PublishModel(m, "m.exr", dir / "b", o), InputError)
      << "unclipped, 8 bits cannot hold it";
  EXPECT_LE(clipped.tiles.fidelity.mean_levels, 0.5);
}

TEST(Site, CoverageTravelsAsAPlane) {
  const Model m = test::GlTestModel({Basis::kPtm, Factoring::kRgb, 3}, 64, 48, 2);
  std::vector<uint8_t> coverage(m.Pixels(), 1);
  for (int x = 0; x < 20; ++x) coverage[x] = 0;
  test::TempDir dir;
  PublishOptions o;
  o.quiet = true;
  o.coverage = &coverage;
  const PublishSummary s = PublishModel(m, "m.exr", dir / "site", o);
  const cv::Mat tile = cv::imread((dir / "site" / "coverage_files" / "6" / "0_0.png").string(),
                                  cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(tile.empty());
  EXPECT_EQ(tile.at<unsigned char>(0, 0), 0);
  EXPECT_EQ(tile.at<unsigned char>(0, 25), 255);
  EXPECT_EQ(tile.at<unsigned char>(10, 0), 255);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "site" / "model.json"));
  EXPECT_EQ(j["coverage_plane"].get<int>(), s.layout.coverage_plane);
}

}  // namespace
}  // namespace ptm::publish

namespace ptm::publish {
namespace {

// Every file of two sites, byte for byte, but model.json's fidelity (sums in threads' order).
void ExpectSameTiles(const fs::path& a, const fs::path& b) {
  long files = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file() || e.path().filename() == "model.json") continue;
    const fs::path other = b / fs::relative(e.path(), a);
    std::ifstream fa(e.path(), std::ios::binary), fb(other, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(fa)), {}),
        sb((std::istreambuf_iterator<char>(fb)), {});
    EXPECT_EQ(sa, sb) << other;
    ++files;
  }
  EXPECT_GT(files, 20);
}

// A model with a coverage channel whose empty pixels cross the bands' seams.
Model CoveredModel(int width, int height) {
  Model m = test::GlTestModel({Basis::kHsh9, Factoring::kMalzbender, 3}, width, height, 7, 0.03f);
  m.has_coverage = true;
  m.coverage.assign(m.Pixels(), 1.0f);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (std::hypot(x - 100, y - 254) < 30) m.coverage[static_cast<size_t>(y) * width + x] = 0;
  return m;
}

TEST(Streaming, AnExrStreamedBandByBandGivesTheSiteOfTheModelInMemory) {
  const Model m = CoveredModel(310, 561);  // Three tile rows at full size, the last one odd.
  test::TempDir dir;
  WriteNativeModel(dir / "m.exr", m);
  PublishOptions o;
  o.quiet = true;
  {  // The same model ZIP-compressed: its rows through OpenEXR's frame buffers, not raw.
    Imf::Header header = internal::NativeModelHeader(m);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::OutputFile out((dir / "zip.exr").c_str(), header);
    out.setFrameBuffer(internal::NativeModelRows(m, m.coeffs.data(), m.chroma.data(),
                                                 m.coverage.data(), 0, m.height));
    out.writePixels(m.height);
  }
  const PublishSummary held = PublishModel(m, "m.exr", dir / "held", o);
  EXPECT_GE(held.layout.coverage_plane, 0) << "the coverage channel is published";
  for (const char* file : {"m.exr", "zip.exr"}) {
    SCOPED_TRACE(file);
    const std::unique_ptr<ModelRows> rows = OpenModelRows(dir / file);
    const PublishSummary streamed = PublishModel(*rows, file, dir / "streamed", o);
    ExpectSameTiles(dir / "held", dir / "streamed");
    uint64_t bytes = 0;  // What the summary counts as written is what the folder holds.
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir / "streamed"))
      if (e.is_regular_file()) bytes += e.file_size();
    EXPECT_EQ(streamed.site_bytes, bytes);
    EXPECT_EQ(held.tiles.fidelity.samples, streamed.tiles.fidelity.samples);
    EXPECT_NEAR(held.tiles.fidelity.mean_levels, streamed.tiles.fidelity.mean_levels, 1e-9);
    fs::remove_all(dir / "streamed");
  }
  const std::unique_ptr<ModelRows> rows = OpenModelRows(dir / "m.exr");
  // The sampled rows the ranges read: rows 5, 8, 11 of the file as of the model.
  Model band;
  rows->Read(5, 3, 3, &band);
  ASSERT_EQ(band.height, 3);
  for (int r = 0; r < 3; ++r)
    for (int x = 0; x < m.width; x += 37) {
      const size_t p = static_cast<size_t>(5 + 3 * r) * m.width + x, q = r * m.width + x;
      EXPECT_EQ(band.coeffs[q * m.FloatsPerPixel() + 4], m.coeffs[p * m.FloatsPerPixel() + 4]);
      EXPECT_EQ(band.chroma[q * 3 + 2], m.chroma[p * 3 + 2]);
      EXPECT_EQ(band.coverage[q], m.coverage[p]);
    }
}

// The half size is made band by band from the full size's rows: across the bands' seams it
// must be the full size halved whole (PNG tiles: the 8-bit planes exactly).
TEST(Streaming, TheHalfSizeIsTheFullSizeHalvedAcrossBands) {
  const Model m = CoveredModel(300, 521);
  test::TempDir dir;
  PublishOptions o;
  o.quiet = true;
  o.tile_format = "png";
  PublishModel(m, "m.exr", dir / "site", o);
  const DziGeometry g{m.width, m.height, 254, 1};
  auto level_image = [&](int level) {  // planes_0 at `level`, from its tiles' cores.
    const cv::Size size = g.LevelSize(level);
    cv::Mat full(size, CV_8UC3);
    for (int r = 0; r < g.Rows(level); ++r)
      for (int c = 0; c < g.Columns(level); ++c) {
        const cv::Mat t = cv::imread((dir / "site" / "planes_0_files" / std::to_string(level) /
                                      (std::to_string(c) + "_" + std::to_string(r) + ".png"))
                                         .string(),
                                     cv::IMREAD_COLOR);
        const cv::Rect core(c * 254, r * 254, std::min(254, size.width - c * 254),
                            std::min(254, size.height - r * 254));
        t(cv::Rect(c == 0 ? 0 : 1, r == 0 ? 0 : 1, core.width, core.height)).copyTo(full(core));
      }
    return full;
  };
  const cv::Mat top = level_image(g.MaxLevel()), half = level_image(g.MaxLevel() - 1);
  EXPECT_EQ(cv::norm(HalveImage(top), half, cv::NORM_INF), 0.0);
}

TEST(Streaming, ADamagedRowBeyondTheFirstBandsIsRefusedAndNothingWritten) {
  Model m = CoveredModel(64, 600);
  m.coeffs[(static_cast<size_t>(517) * m.width + 9) * m.FloatsPerPixel() + 2] =
      std::numeric_limits<float>::quiet_NaN();  // An odd row: only the full pass reads it.
  test::TempDir dir;
  WriteNativeModel(dir / "m.exr", m);
  const std::unique_ptr<ModelRows> rows = OpenModelRows(dir / "m.exr");
  PublishOptions o;
  o.quiet = true;
  try {
    PublishModel(*rows, (dir / "m.exr").string(), dir / "site", o);
    FAIL() << "no refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "site"));
}

}  // namespace
}  // namespace ptm::publish
