// The `ptm` command line end to end: help, the photo -> model -> relit PNG path, lights as
// people type them, and the exit codes and messages for bad input (design.md: 1 usage,
// 2 bad input, 3 numerical failure, 4 more memory than there is), with no output left behind
// on failure.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "capture/codecs/image_io.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

using Result = test::CommandResult;

Result Ptm(const std::string& args) { return test::RunCommand(std::string(PTM_BINARY) + " " + args); }

// A small scene: 64x48, 24 lights, one bump, 8-bit PNG.
void WriteScene(const fs::path& path, int lights = 24, const std::string& extra = "") {
  std::ofstream(path) << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": 64, "height": 48},
    "seed": 3, "surface": {"height_scale": 1.0, "features": [{"type": "bump", "center_px": [30, 24],
    "sigma_px": 8, "height_px": 6}]}, "albedo": {"color": [0.7, 0.5, 0.3]},
    "lights": {"type": "spiral", "count": )" << lights << R"(, "min_elevation_deg": 15, "max_elevation_deg": 80},
    "heldout_lights": {"type": "spiral", "count": 6, "min_elevation_deg": 20, "max_elevation_deg": 70,
    "azimuth_offset_deg": 20})" << extra << "}";
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteScene(dir_ / "scene.json");
    Result r = Ptm("simulate " + (dir_ / "scene.json").string() + " -o " + (dir_ / "cap").string() + " --quiet");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  test::TempDir dir_;
};

TEST_F(Cli, HelpDescribesEveryStage) {
  Result r = Ptm("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* stage : {"simulate", "capture", "fit", "render", "info", "evaluate"})
    EXPECT_NE(r.output.find(stage), std::string::npos) << stage;
  Result fit = Ptm("fit --help");
  EXPECT_EQ(fit.code, 0);
  for (const char* option : {"--basis", "--factoring", "--format", "--no-refit", "--linear", "--report", "--quiet"})
    EXPECT_NE(fit.output.find(option), std::string::npos) << option;
}

TEST_F(Cli, PhotosToModelToRelitPngInEveryFormat) {
  for (const std::string model : {"m.exr", "m.ptm", "m.rti"}) {
    Result fit = Ptm("fit " + Path("cap/capture.json") + " -o " + Path(model) + " --quiet");
    ASSERT_EQ(fit.code, 0) << fit.output;
    Result render = Ptm("render " + Path(model) + " --light -0.3,0.5,0.8 -o " + Path(model + ".png"));
    ASSERT_EQ(render.code, 0) << render.output;
    cv::Mat png = cv::imread(Path(model + ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(png.cols, 64);
    ASSERT_EQ(png.rows, 48);
    EXPECT_EQ(png.depth(), CV_8U);  // Same value space as the 8-bit photos.
    Result info = Ptm("info " + Path(model));
    EXPECT_EQ(info.code, 0);
    EXPECT_NE(info.output.find("64x48"), std::string::npos) << info.output;
  }
}

TEST_F(Cli, LightsAsPeopleTypeThem) {
  ASSERT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path("m.exr") + " -q").code, 0);
  for (const std::string light : {"--light -0.3,0.5,0.8", "--light=-0.3,0.5,0.8", "--light 0.5,0.3",
                                  "--light az=30,el=45", "-l -0.2,-0.1,0.9"})
    EXPECT_EQ(Ptm("render " + Path("m.exr") + " " + light + " -o " + Path("r.png") + " -q").code, 0) << light;
  Result bad = Ptm("render " + Path("m.exr") + " --light 2,2 -o " + Path("r.png"));
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("unit disc"), std::string::npos) << bad.output;
}

TEST_F(Cli, FitReportHasConditioningResidualsAndHoldout) {
  ASSERT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path("m.exr") + " --report " + Path("fit.json") +
                " --holdout 3 -q").code, 0);
  std::ifstream in(Path("fit.json"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  for (const char* key : {"condition_number", "singular_values", "residual", "holdout", "psnr_db", "basis_selection"})
    EXPECT_NE(text.find(key), std::string::npos) << key;
}

TEST_F(Cli, BadInputExitsTwoNamingTheFileAndLeavesNoOutput) {
  std::ofstream(Path("garbage.ptm")) << "PTM_1.2\nPTM_FORMAT_RGB\n4000000000\n4000000000\n";
  Result r = Ptm("render " + Path("garbage.ptm") + " --light 0,0,1 -o " + Path("out.png"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("garbage.ptm"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("out.png")));

  Result missing = Ptm("fit " + Path("nope.json") + " -o " + Path("m.exr"));
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("nope.json"), std::string::npos);

  // A corrupt photo: the fit names it and writes no model.
  std::ofstream(Path("cap/images/img_005.png"), std::ios::trunc) << "not a png";
  Result corrupt = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("bad.exr"));
  EXPECT_EQ(corrupt.code, 2) << corrupt.output;
  EXPECT_NE(corrupt.output.find("img_005.png"), std::string::npos) << corrupt.output;
  EXPECT_FALSE(fs::exists(Path("bad.exr")));
  for (const auto& e : fs::directory_iterator(dir_.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();

  Result usage = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("m.exr") + " --basis cubic");
  EXPECT_EQ(usage.code, 1) << usage.output;
}

TEST_F(Cli, OneRingOfLightsFailsWithExitThreeWhenAsked) {
  std::ofstream(dir_ / "ring.json") << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": 32, "height": 24},
    "seed": 3, "surface": {"height_scale": 1.0, "features": []}, "albedo": {"color": [0.7, 0.5, 0.3]},
    "lights": {"type": "rings", "rings": [{"elevation_deg": 40, "count": 20}]},
    "heldout_lights": {"type": "spiral", "count": 4, "min_elevation_deg": 20, "max_elevation_deg": 70}})";
  Result sim = Ptm("simulate " + Path("ring.json") + " -o " + Path("ring") + " -q");
  ASSERT_EQ(sim.code, 0) << sim.output;
  Result strict = Ptm("fit " + Path("ring/capture.json") + " -o " + Path("ring.exr") + " --basis ptm --fail-ill-conditioned");
  EXPECT_EQ(strict.code, 3) << strict.output;
  EXPECT_NE(strict.output.find("condition number"), std::string::npos) << strict.output;
  Result lenient = Ptm("fit " + Path("ring/capture.json") + " -o " + Path("ring.exr") + " --basis ptm");
  EXPECT_EQ(lenient.code, 0) << lenient.output;
  EXPECT_NE(lenient.output.find("warning"), std::string::npos) << lenient.output;
}

// An .lp as RTIBuilder writes it: absolute Windows paths, CRLF; images matched by basename.
void WriteWindowsLp(const fs::path& truth_lp, const fs::path& out) {
  std::ifstream in(truth_lp);
  std::string line;
  std::getline(in, line);
  std::ofstream lp(out, std::ios::binary);
  lp << line << "\r\n";
  while (std::getline(in, line)) lp << "H:\\RTI\\jpeg exports\\" << line << "\r\n";
}

TEST_F(Cli, CaptureAndFitReadLpFilesFromTheWild) {
  WriteWindowsLp(dir_ / "cap/truth/lights_camera.lp", dir_ / "cap/images/lights.lp");
  Result capture = Ptm("capture " + Path("cap/images") + " --lp " + Path("cap/images/lights.lp") + " -o " +
                       Path("manifest.json"));
  ASSERT_EQ(capture.code, 0) << capture.output;
  Result info = Ptm("info " + Path("manifest.json"));
  EXPECT_NE(info.output.find("24 images, 24 with lights"), std::string::npos) << info.output;
  ASSERT_EQ(Ptm("fit " + Path("manifest.json") + " -o " + Path("a.exr") + " --basis ptm -q").code, 0);
  ASSERT_EQ(Ptm("fit " + Path("cap/images/lights.lp") + " -o " + Path("b.exr") + " --basis ptm -q").code, 0);
  Result a = Ptm("evaluate " + Path("a.exr") + " " + Path("cap/truth/heldout.lp"));
  Result b = Ptm("evaluate " + Path("b.exr") + " " + Path("cap/truth/heldout.lp"));
  ASSERT_EQ(a.code, 0) << a.output;
  // The same images and lights by either route: the same model, the same PSNR (evaluate's
  // output names each model, so the names are taken out before comparing).
  auto numbers = [](std::string text, const std::string& model) {
    for (size_t at; (at = text.find(model)) != std::string::npos;) text.erase(at, model.size());
    return text.substr(text.find("PSNR"));
  };
  EXPECT_EQ(numbers(a.output, Path("a.exr")), numbers(b.output, Path("b.exr")));
}

TEST_F(Cli, CaptureNamesTheImageThatDoesNotMatch) {
  cv::imwrite(Path("cap/images/img_007.png"), cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3)));
  Result r = Ptm("capture " + Path("cap/images") + " -o " + Path("m.json"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("img_007.png"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Path("m.json")));
}

TEST_F(Cli, SixteenBitAndFloatPhotosRenderInTheirOwnValueSpace) {
  for (const std::string output : {R"("output": {"format": "png", "bit_depth": 16})", R"("output": {"format": "exr"})"}) {
    WriteScene(dir_ / "deep.json", 20, ", " + output);
    fs::remove_all(dir_ / "deep");
    ASSERT_EQ(Ptm("simulate " + Path("deep.json") + " -o " + Path("deep") + " -q").code, 0) << output;
    Result fit = Ptm("fit " + Path("deep/capture.json") + " -o " + Path("deep.exr") + " -q");
    ASSERT_EQ(fit.code, 0) << fit.output;
    ASSERT_EQ(Ptm("render " + Path("deep.exr") + " --light 0.2,0.3 -o " + Path("deep.png") + " -q").code, 0);
    cv::Mat png = cv::imread(Path("deep.png"), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(png.depth(), CV_16U) << output;  // 16-bit and float photos give 16-bit renders.
    Result info = Ptm("info " + Path("deep.exr"));
    EXPECT_NE(info.output.find(output.find("exr") != std::string::npos ? "value_max 1" : "value_max 65535"),
              std::string::npos) << info.output;
  }
}

// `ptm info IMAGE` says what the image's own tags say of its encoding, or that they say nothing.
TEST(CliInfo, ImagesShowWhatTheirEncodingTagsSay) {
  test::TempDir dir;
  const cv::Mat photo(6, 8, CV_8UC3, cv::Scalar(10, 120, 240));
  ImageWriteOptions srgb, linear;
  srgb.encoding_tag = Encoding::Srgb();
  linear.encoding_tag = Encoding::Linear();
  WriteImageAtomic(dir / "srgb.jpg", photo, srgb);
  WriteImageAtomic(dir / "linear.png", photo, linear);
  WriteImageAtomic(dir / "plain.png", photo, ImageWriteOptions{});
  WriteExrImage(dir / "light.exr", cv::Mat(2, 2, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)));
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"srgb.jpg", "encoding: srgb (file tags: EXIF ColorSpace 1 (sRGB))"},
      {"linear.png", "encoding: linear (file tags: PNG gAMA 100000: gamma 1 (linear))"},
      {"plain.png", "encoding: the file's tags say nothing"},
      {"light.exr", "encoding: linear (file tags: OpenEXR: linear)"}};
  for (const auto& [name, line] : expected) {
    Result r = Ptm("info " + (dir / name).string());
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(line), std::string::npos) << r.output;
  }
}

// A model too big for the memory left is refused from its header, before anything is allocated,
// naming the file and the numbers, with exit 4; PTM_MEMORY_LIMIT_MIB stands in for a small
// machine. The 64x48 HSH-16 .exr needs 64 * 48 * 48 floats (576 KiB) plus the render: over 0 MiB.
TEST_F(Cli, ModelsBeyondTheMemoryAreRefusedBeforeReading) {
  for (const std::string model : {"m.exr", "m.rti", "m.ptm"}) {
    ASSERT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path(model) + " -q").code, 0);
    Result r = test::RunCommand("PTM_MEMORY_LIMIT_MIB=0 " + std::string(PTM_BINARY) + " render " + Path(model) +
                                " --light 0,0,1 -o " + Path("big.png"));
    EXPECT_EQ(r.code, 4) << r.output;
    EXPECT_NE(r.output.find(model), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("MiB"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("PTM_MEMORY_LIMIT_MIB"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(Path("big.png")));
    Result view = test::RunCommand("PTM_MEMORY_LIMIT_MIB=0 " + std::string(PTM_BINARY) + " view " + Path(model) +
                                   " --screenshot " + Path("big.png"));
    EXPECT_EQ(view.code, 4) << view.output;
    // Enough memory: the same command renders.
    Result ok = test::RunCommand("PTM_MEMORY_LIMIT_MIB=64 " + std::string(PTM_BINARY) + " render " + Path(model) +
                                 " --light 0,0,1 -q -o " + Path("small.png"));
    EXPECT_EQ(ok.code, 0) << ok.output;
  }
  Result bad = test::RunCommand("PTM_MEMORY_LIMIT_MIB=lots " + std::string(PTM_BINARY) + " render " + Path("m.exr") +
                                " --light 0,0,1 -o " + Path("big.png"));
  EXPECT_EQ(bad.code, 1) << bad.output;
}

}  // namespace
}  // namespace ptm


namespace ptm {
namespace {
// The learned kind's compact form end to end: fit to .json (its report's quantisation summary),
// info, render and evaluate read it; a polynomial to .json is a usage error (1); a damaged
// image is bad input (2) naming the image.
TEST_F(Cli, LearnedModelToCompactJsonAndBack) {
  Result fit = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("c/m.json") + " --basis rbf --planes 9 --report " +
                   Path("fit.json"));
  ASSERT_EQ(fit.code, 0) << fit.output;
  EXPECT_NE(fit.output.find("compact form: 9 planes in 3 PNG images"), std::string::npos) << fit.output;
  std::ifstream report(Path("fit.json"));
  const std::string text((std::istreambuf_iterator<char>(report)), {});
  EXPECT_NE(text.find("quantisation_rms_levels_estimate"), std::string::npos);
  Result info = Ptm("info " + Path("c/m.json"));
  EXPECT_EQ(info.code, 0) << info.output;
  EXPECT_NE(info.output.find("basis rbf (9 terms)"), std::string::npos) << info.output;
  EXPECT_EQ(Ptm("render " + Path("c/m.json") + " -l 0.2,0.3,0.9 -o " + Path("c.png")).code, 0);
  Result eval = Ptm("evaluate " + Path("c/m.json") + " " + Path("cap/truth/heldout.lp"));
  EXPECT_EQ(eval.code, 0) << eval.output;
  EXPECT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path("p.json") + " --basis hsh9 --quiet").code, 1);
  fs::path image;
  for (const auto& e : fs::directory_iterator(dir_ / "c"))
    if (e.path().extension() == ".png") image = e.path();
  ASSERT_FALSE(image.empty());
  std::ofstream(image, std::ios::binary | std::ios::app) << "x";
  Result bad = Ptm("render " + Path("c/m.json") + " -l 0,0,1 -o " + Path("d.png"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find(image.filename().string()), std::string::npos) << bad.output;
}
}  // namespace
}  // namespace ptm
