// What a pixel means, end to end (issue 21): the encoding every stage agrees on, from the files'
// tags, the Lambertian test or a person; the fit space as a choice of its own; validity masks
// given to `ptm capture`, and the bad input around them.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "capture/base/atomic_file.h"
#include "capture/codecs/image_io.h"
#include "capture/manifest.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using Result = test::CommandResult;

Result Ptm(const std::string& args) { return test::RunCommand(std::string(PTM_BINARY) + " " + args); }

// 80x60, 30 lights, a bump and a ridge, 8-bit PNG in `encoding` ("linear" or "srgb").
void WriteScene(const fs::path& path, const std::string& encoding) {
  std::ofstream(path) << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": 80, "height": 60},
    "seed": 5, "surface": {"height_scale": 1.0, "features": [{"type": "bump", "center_px": [30, 28],
    "sigma_px": 9, "height_px": 7}, {"type": "ridge", "points_px": [[10, 50], [70, 40]], "sigma_px": 3,
    "height_px": 3}]}, "albedo": {"color": [0.7, 0.5, 0.3]},
    "lights": {"type": "spiral", "count": 30, "min_elevation_deg": 15, "max_elevation_deg": 80},
    "heldout_lights": {"type": "spiral", "count": 6, "min_elevation_deg": 20, "max_elevation_deg": 70,
    "azimuth_offset_deg": 20}, "output": {"format": "png", "encoding": ")" << encoding << R"("}})";
}

class PixelMeaning : public ::testing::Test {
 protected:
  void Simulate(const std::string& name, const std::string& encoding) {
    WriteScene(dir_ / (name + ".json"), encoding);
    const Result r = Ptm("simulate " + Path(name + ".json") + " -o " + Path(name) + " -q");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  double HeldOutPsnr(const std::string& model, const std::string& capture) {
    const Result r = Ptm("evaluate " + Path(model) + " " + Path(capture + "/truth/heldout.lp"));
    EXPECT_EQ(r.code, 0) << r.output;
    return std::stod(r.output.substr(r.output.find("PSNR") + 5));
  }
  test::TempDir dir_;
};

// The bug of issue 21: `ptm render` of a linear-light fit of sRGB photographs wrote dark
// images (78 levels where the photograph has 126). Both fit spaces now render what the camera
// saw: the linear fit within 0.3 dB of the code-value fit at held-out lights (the target), and
// its relit PNG's mean within 1.5 levels of the held-out photograph's (rounding and the fit's
// own error).
TEST_F(PixelMeaning, LinearFitsOfSrgbPhotographsRenderAsTheCameraSaw) {
  Simulate("cap", "srgb");
  ASSERT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path("code.exr") + " -q").code, 0);
  const Result linear = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("linear.exr") + " --fit-space linear -q");
  ASSERT_EQ(linear.code, 0) << linear.output;
  EXPECT_GE(HeldOutPsnr("linear.exr", "cap"), HeldOutPsnr("code.exr", "cap") - 0.3);
  std::ifstream lp(Path("cap/truth/heldout.lp"));
  std::string count, name, x, y, z;
  lp >> count >> name >> x >> y >> z;
  const Result render = Ptm("render " + Path("linear.exr") + " --light " + x + "," + y + "," + z + " -o " +
                            Path("relit.png") + " -q");
  ASSERT_EQ(render.code, 0) << render.output;
  const cv::Mat relit = cv::imread(Path("relit.png")), photo = cv::imread(Path("cap/truth/" + name));
  ASSERT_FALSE(relit.empty());
  ASSERT_FALSE(photo.empty());
  EXPECT_NEAR(cv::mean(relit)[1], cv::mean(photo)[1], 1.5);
  const Result info = Ptm("info " + Path("linear.exr"));
  EXPECT_NE(info.output.find("fitted in linear light"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("encoded srgb"), std::string::npos) << info.output;
}

// A linear-light fit written to .ptm or .rti (whose viewers take coefficients as display
// values) is converted, per channel, to display values and says what that cost; it was
// refused before. Its render matches the linear .exr's within twice the conversion's stated
// RMS plus a level (rounding of two 8-bit PNGs and of the .rti's 8-bit coefficients).
TEST_F(PixelMeaning, LinearFitsForPtmAndRtiAreConvertedToDisplayValuesAndSaySo) {
  Simulate("cap", "srgb");
  ASSERT_EQ(Ptm("fit " + Path("cap/capture.json") + " -o " + Path("linear.exr") +
                " --fit-space linear -q")
                .code,
            0);
  const Result rti = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("linear.rti") +
                         " --fit-space linear --report " + Path("rti.json"));
  ASSERT_EQ(rti.code, 0) << rti.output;
  EXPECT_NE(rti.output.find("linear-light model converted"), std::string::npos) << rti.output;
  std::ifstream in(Path("rti.json"));
  const double rms = nlohmann::json::parse(in).at("conversion").at("rms_levels").get<double>();
  EXPECT_GT(rms, 0);
  for (const char* light : {"0.3,0.2,0.93", "-0.6,0.4,0.69"}) {
    ASSERT_EQ(
        Ptm("render " + Path("linear.exr") + " --light " + light + " -o " + Path("a.png") + " -q")
            .code,
        0);
    ASSERT_EQ(
        Ptm("render " + Path("linear.rti") + " --light " + light + " -o " + Path("b.png") + " -q")
            .code,
        0);
    cv::Mat a, b, diff;
    cv::imread(Path("a.png")).convertTo(a, CV_32F);
    cv::imread(Path("b.png")).convertTo(b, CV_32F);
    ASSERT_EQ(a.size(), b.size());
    cv::multiply(a - b, a - b, diff);
    EXPECT_LE(std::sqrt(cv::mean(diff)[1]), 2 * rms + 1) << light;
  }
  const Result info = Ptm("info " + Path("linear.rti"));
  EXPECT_EQ(info.output.find("fitted in linear light"), std::string::npos) << info.output;
  // An LRGB .ptm's one luminance cannot hold a per-channel conversion: refused, naming the fix.
  const Result lrgb = Ptm("fit " + Path("cap/capture.json") + " -o " + Path("l.ptm") +
                          " --fit-space linear --format lrgb");
  EXPECT_EQ(lrgb.code, 1) << lrgb.output;
  EXPECT_NE(lrgb.output.find("--format rgb"), std::string::npos) << lrgb.output;
}

// `ptm capture` says what the files' tags say; a manifest that the tags contradict stops the
// fit (exit 2, naming the file, nothing written) unless --encoding forces it, with a warning.
TEST_F(PixelMeaning, TagsDecideAndContradictionsAreNamed) {
  Simulate("cap", "srgb");
  const Result capture = Ptm("capture " + Path("cap/images") + " --lp " + Path("cap/truth/lights_camera.lp") +
                             " -o " + Path("manifest.json"));
  ASSERT_EQ(capture.code, 0) << capture.output;
  EXPECT_NE(capture.output.find("encoding srgb (file tags: PNG sRGB chunk)"), std::string::npos) << capture.output;
  Capture wrong = ReadCapture(Path("manifest.json"));
  wrong.encoding = Encoding::Linear("stated");
  WriteCapture(Path("wrong.json"), wrong);
  const Result refused = Ptm("fit " + Path("wrong.json") + " -o " + Path("m.exr") + " --fit-space linear");
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("img_"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("--encoding"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(Path("m.exr")));
  const Result forced = Ptm("fit " + Path("wrong.json") + " -o " + Path("m.exr") + " --fit-space linear --encoding linear");
  EXPECT_EQ(forced.code, 0) << forced.output;
  EXPECT_NE(forced.output.find("overrides the files' tags"), std::string::npos) << forced.output;
  EXPECT_EQ(Ptm("fit " + Path("wrong.json") + " -o " + Path("n.exr") + " --encoding adobe").code, 1);
}

// Files that say nothing: the Lambertian test reads the photographs, linear ones as linear and
// sRGB ones as sRGB (the simulator's matte relief is Lambertian in linear light).
TEST_F(PixelMeaning, UntaggedPhotographsAreReadByTheLambertianTest) {
  for (const std::string encoding : {"linear", "srgb"}) {
    Simulate(encoding, encoding);
    fs::create_directories(dir_ / (encoding + "_plain"));
    for (const auto& entry : fs::directory_iterator(dir_ / encoding / "images")) {
      const cv::Mat image = ReadImage(entry.path());  // Rewritten without any tag.
      WriteImageAtomic(dir_ / (encoding + "_plain") / entry.path().filename(), image);
    }
    const Result capture = Ptm("capture " + Path(encoding + "_plain") + " --lp " +
                               Path(encoding + "/truth/lights_camera.lp") + " -o " + Path(encoding + ".json"));
    ASSERT_EQ(capture.code, 0) << capture.output;
    const Capture c = ReadCapture(Path(encoding + ".json"));
    ASSERT_TRUE(c.encoding);
    EXPECT_EQ(c.encoding->Name(), encoding) << c.encoding->source;
    EXPECT_NE(c.encoding->source.find("Lambertian test"), std::string::npos) << c.encoding->source;
  }
}

// --mask: a file for every image or a folder of one per image, carried in the manifest; a mask
// of the wrong size, one that is not an image and one that leaves no valid pixel are each an
// error naming the file (exit 2), and no manifest is written.
TEST_F(PixelMeaning, CaptureMasksAreCheckedAndCarried) {
  Simulate("cap", "srgb");
  const std::string head = "capture " + Path("cap/images") + " --lp " + Path("cap/truth/lights_camera.lp");
  cv::Mat ok(60, 80, CV_8U, cv::Scalar(255)), small(30, 40, CV_8U, cv::Scalar(255)), none(60, 80, CV_8U, cv::Scalar(0));
  cv::imwrite(Path("ok.png"), ok);
  cv::imwrite(Path("small.png"), small);
  cv::imwrite(Path("none.png"), none);
  std::ofstream(Path("text.png")) << "not an image";
  const Result good = Ptm(head + " --mask " + Path("ok.png") + " -o " + Path("masked.json"));
  ASSERT_EQ(good.code, 0) << good.output;
  EXPECT_EQ(ReadCapture(Path("masked.json")).ValidMaskOf(3), fs::path(Path("ok.png")));
  for (const std::string bad : {"small.png", "none.png", "text.png"}) {
    const Result r = Ptm(head + " --mask " + Path(bad) + " -o " + Path("bad.json"));
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(Path("bad.json"))) << bad;
  }
  fs::create_directories(dir_ / "masks");
  for (const auto& entry : fs::directory_iterator(dir_ / "cap" / "images"))
    if (entry.path().filename() != "img_007.png") cv::imwrite((dir_ / "masks" / entry.path().filename()).string(), ok);
  const Result missing = Ptm(head + " --mask " + Path("masks") + " -o " + Path("bad.json"));
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("img_007"), std::string::npos) << missing.output;
  cv::imwrite((dir_ / "masks" / "img_007.png").string(), ok);
  ASSERT_EQ(Ptm(head + " --mask " + Path("masks") + " -o " + Path("each.json")).code, 0);
  EXPECT_EQ(ReadCapture(Path("each.json")).ValidMaskOf(7), dir_ / "masks" / "img_007.png");
}

}  // namespace
}  // namespace ptm
