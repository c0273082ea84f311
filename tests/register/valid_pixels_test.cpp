// Issue 21, register's part, through `ptm register`: the validity mask of every registered image
// (beyond the turned frame, the static surround, the turning disc, the images' own masks), carried
// in capture.json and read by `ptm fit`; bad masks and discs; and the encoding, taken from the
// files' tags or the manifest (a gamma decoded as that gamma), or decided by the Lambertian test
// after alignment, and recorded for the stages after.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/codecs/encoding_tags.h"
#include "capture/valid_mask.h"
#include "register/registration_io.h"
#include "tests/register/register_test_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

test::CommandResult Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The scene of the register CLI tests: 160x120, 10 images turning 0..10 degrees about the
// centre (79.5, 59.5) in a dark static surround beyond radius 58.
fs::path Scene(const test::RegisterTempDir& dir, const std::string& output = "") {
  std::string scene = test::TurntableScene(160, 120, 10, "\"max_deg\": 10", 58);
  if (!output.empty()) scene.insert(scene.rfind('}'), ", \"output\": " + output);
  return test::SimulateScene(dir.path(), scene);
}

double Radius(const cv::Point& p, const cv::Point2d& c) { return std::hypot(p.x - c.x, p.y - c.y); }

// The share of the pixels between two radii about `c` that `mask` holds valid.
double ValidShare(const cv::Mat& mask, const cv::Point2d& c, double r0, double r1) {
  long in = 0, valid = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      const double r = Radius({x, y}, c);
      if (r < r0 || r >= r1) continue;
      ++in, valid += mask.at<uint8_t>(y, x) != 0;
    }
  return in ? static_cast<double>(valid) / static_cast<double>(in) : -1;
}

TEST(ValidPixels, EveryRegisteredImageHasAMaskThatTheCaptureCarriesAndTheFitReads) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir), out = dir / "reg";
  const test::CommandResult r = Ptm("register " + cap.string() + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("validity masks"), std::string::npos) << r.output;
  const Capture registered = ReadCapture(out / "capture.json");
  ASSERT_EQ(registered.images.size(), 10u);
  EXPECT_TRUE(registered.valid_mask.empty());
  const nlohmann::json reg = ReadJson(out / "registration.json");
  for (size_t i = 0; i < registered.images.size(); ++i) {
    const CaptureImage& im = registered.images[i];
    EXPECT_EQ(im.valid_mask, out / "masks" / im.path.filename()) << im.path;
    const cv::Mat mask = ReadValidMask(im.valid_mask, cv::Size(160, 120));  // What the fit reads.
    EXPECT_NEAR(cv::countNonZero(mask) / 19200.0, reg["images"][i]["valid_fraction"].get<double>(),
                1e-12);
    EXPECT_EQ(reg["images"][i]["valid_mask"], "masks/" + im.path.filename().string());
  }
  // The reference is taken whole; the most turned image (10 degrees about the centre) loses its
  // corners, which come from beyond its frame, and keeps its middle.
  const cv::Mat reference = cv::imread((out / "masks/img_000.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat turned = cv::imread((out / "masks/img_009.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(turned.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(reference), 19200);
  for (const cv::Point& corner :
       {cv::Point(0, 0), cv::Point(159, 0), cv::Point(0, 119), cv::Point(159, 119)})
    EXPECT_EQ(turned.at<uint8_t>(corner), 0) << corner;
  EXPECT_EQ(turned.at<uint8_t>(60, 80), 255);
  EXPECT_GT(reg["summary"]["valid_fraction_min"].get<double>(), 0.8);
  EXPECT_LT(reg["summary"]["valid_fraction_min"].get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(out / "valid_common.png"));
  // Where a person looks: the checkerboard tints what the mask leaves out (magenta: blue and red
  // well above green) in the turned image's corner, not in its middle.
  const cv::Mat checker = cv::imread((out / "overlays/009_img_009_checker.png").string());
  const int caption = checker.rows - 120;
  const cv::Vec3b corner = checker.at<cv::Vec3b>(caption + 1, 1),
                  middle = checker.at<cv::Vec3b>(caption + 60, 80);
  EXPECT_GT(corner[0], corner[1] + 60);
  EXPECT_GT(corner[2], corner[1] + 60);
  EXPECT_LT(std::abs(middle[0] - middle[1]), 3);
  const test::CommandResult fit =
      Ptm("fit " + (out / "capture.json").string() + " -o " + (dir / "m.exr").string() + " -q");
  EXPECT_EQ(fit.code, 0) << fit.output;
}

// A textured surround that does not turn, beyond the disc of radius 74 that does: every mask
// leaves it out (the static background register finds), and keeps the disc.
TEST(ValidPixels, TheStaticSurroundIsNotTheObject) {
  test::RegisterTempDir dir;
  const fs::path cap =
      test::SimulateScene(dir.path(), test::TurntableScene(200, 150, 16, "\"max_deg\": 15", 72));
  cv::Mat pattern(150, 200, CV_8UC3);
  cv::RNG rng(11);
  rng.fill(pattern, cv::RNG::UNIFORM, 40, 220);
  cv::GaussianBlur(pattern, pattern, cv::Size(0, 0), 1.5);
  cv::Mat outside(150, 200, CV_8U, cv::Scalar(255));
  cv::circle(outside, cv::Point(100, 75), 74, 0, -1);
  for (const CaptureImage& im : ReadCapture(cap).images) {
    cv::Mat img = cv::imread(im.path.string());
    pattern.copyTo(img, outside);
    cv::imwrite(im.path.string(), img);
  }
  const fs::path out = dir / "reg";
  const test::CommandResult r =
      Ptm("register " + cap.string() + " -o " + out.string() + " -q --no-overlays");
  ASSERT_EQ(r.code, 0) << r.output;
  const cv::Point2d c(99.5, 74.5);
  for (const CaptureImage& im : ReadCapture(out / "capture.json").images) {
    const cv::Mat mask = ReadValidMask(im.valid_mask, cv::Size(200, 150));
    // The turned object reaches radius 72; the static surround is found to within a few pixels
    // of it (the relit model judges each pixel with its neighbours' help: one pixel's growth and
    // the cubic kernel's 2 px).
    EXPECT_LT(ValidShare(mask, c, 78, 1000), 0.01) << im.path.filename();
    EXPECT_GT(ValidShare(mask, c, 0, 66), 0.99) << im.path.filename();
  }
}

// --disc: outside the turning disc nothing is the object, in every image.
TEST(ValidPixels, ATurningDiscGivenLeavesEverythingOutsideIt) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir), out = dir / "reg";
  const test::CommandResult r = Ptm("register " + cap.string() + " -o " + out.string() +
                                    " -q --no-overlays --disc 79.5,59.5,45");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(ReadJson(out / "registration.json")["options"]["disc"],
            nlohmann::json({79.5, 59.5, 45.0}));
  const cv::Point2d c(79.5, 59.5);
  for (const CaptureImage& im : ReadCapture(out / "capture.json").images) {
    const cv::Mat mask = ReadValidMask(im.valid_mask, cv::Size(160, 120));
    EXPECT_EQ(ValidShare(mask, c, 45.01, 1000), 0) << im.path.filename();
    // Inside, all but the rim that the cubic kernel's taps reach across (2 px each way, 2.83 px
    // diagonally, turned or not).
    EXPECT_EQ(ValidShare(mask, c, 0, 42), 1) << im.path.filename();
  }
}

// An image's own validity mask (ptm capture --mask) travels with it: its hole is invalid where
// registration puts it, and nowhere else. The capture's shared mask applies to the others.
TEST(ValidPixels, TheImagesOwnMasksAreResampledWithThem) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir);
  Capture capture = ReadCapture(cap);
  cv::Mat hole(120, 160, CV_8U, cv::Scalar(255));
  hole(cv::Rect(100, 30, 16, 16)).setTo(0);
  cv::imwrite((dir / "hole.png").string(), hole);
  cv::Mat shared(120, 160, CV_8U, cv::Scalar(255));
  shared(cv::Rect(0, 0, 160, 10)).setTo(0);
  cv::imwrite((dir / "shared.png").string(), shared);
  capture.valid_mask = dir / "shared.png";
  capture.images[9].valid_mask = dir / "hole.png";
  WriteCapture(dir / "masked.json", capture);
  const fs::path out = dir / "reg";
  const test::CommandResult r = Ptm("register " + (dir / "masked.json").string() + " -o " +
                                    out.string() + " -q --no-overlays");
  ASSERT_EQ(r.code, 0) << r.output;
  const RegistrationFile file = ReadRegistration(out / "registration.json");
  const cv::Point2d centre =
      reg::Apply(file.images[9].reference_from_image, cv::Point2d(107.5, 37.5));
  const cv::Mat nine = ReadValidMask(out / "masks/img_009.png", cv::Size(160, 120));
  const cv::Mat five = ReadValidMask(out / "masks/img_005.png", cv::Size(160, 120));
  const cv::Point at(static_cast<int>(std::lround(centre.x)),
                     static_cast<int>(std::lround(centre.y)));
  EXPECT_EQ(nine.at<uint8_t>(at), 0);
  EXPECT_EQ(five.at<uint8_t>(at), 255);
  EXPECT_EQ(nine.at<uint8_t>(at + cv::Point(0, 14)),
            255);  // At least 4.7 px below the turned hole (half-extent 8 (cos + sin) <= 9.3).
  EXPECT_EQ(five.at<uint8_t>(2, 80), 0);  // The shared mask's top rows.
  EXPECT_EQ(five.at<uint8_t>(20, 80), 255);
}

// Bad input: nothing written; exit 2 naming the file for a bad mask, 1 naming the option for a bad
// --disc (malformed, or its centre outside the reference image) or --encoding.
TEST(ValidPixels, AMaskOfTheWrongSizeOrADiscOutsideTheImageIsAnError) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir);
  Capture capture = ReadCapture(cap);
  cv::imwrite((dir / "small.png").string(), cv::Mat(100, 160, CV_8U, cv::Scalar(255)));
  capture.images[4].valid_mask = dir / "small.png";
  WriteCapture(dir / "bad.json", capture);
  const test::CommandResult wrong =
      Ptm("register " + (dir / "bad.json").string() + " -o " + (dir / "a").string() + " -q");
  EXPECT_EQ(wrong.code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("small.png"), std::string::npos) << wrong.output;
  EXPECT_NE(wrong.output.find("160x100"), std::string::npos) << wrong.output;
  EXPECT_FALSE(fs::exists(dir / "a"));
  const test::CommandResult outside =
      Ptm("register " + cap.string() + " -o " + (dir / "b").string() + " -q --disc 300,60,40");
  EXPECT_EQ(outside.code, 1) << outside.output;
  EXPECT_NE(
      outside.output.find(
          "--disc centre (300.0, 60.0) lies outside the reference image img_000.png (160x120)"),
      std::string::npos)
      << outside.output;
  EXPECT_FALSE(fs::exists(dir / "b"));
  // Malformed: exit 1 naming the option, nothing written.
  for (const std::string bad : {"--disc 80,60", "--disc 80,60,0", "--disc 80:60:40",
                                "--disc 80,60,40,2", "--disc nan,60,40", "--encoding gamma"}) {
    const test::CommandResult r =
        Ptm("register " + cap.string() + " -o " + (dir / "c").string() + " -q " + bad);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.output;
    EXPECT_NE(r.output.find(bad.substr(0, bad.find(' '))), std::string::npos)
        << bad << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "c"));
}

// The manifest's gamma (and no tags: cv::imwrite writes none) is what the relit model decodes,
// and what the registered capture says.
TEST(ValidPixels, TheManifestsGammaIsUsedAndRecorded) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir, R"({"format": "png", "bit_depth": 16})");
  Capture capture = ReadCapture(cap);
  for (const CaptureImage& im : capture.images) {
    const cv::Mat linear = cv::imread(im.path.string(), cv::IMREAD_UNCHANGED);
    cv::Mat f, coded;
    linear.convertTo(f, CV_32F, 1 / 65535.0);
    cv::pow(f, 1 / 2.2, f);
    f.convertTo(coded, CV_8U, 255);
    cv::imwrite(im.path.string(), coded);
  }
  capture.encoding = Encoding::Gamma(2.2, "stated by the photographer");
  WriteCapture(dir / "gamma.json", capture);
  const fs::path out = dir / "reg";
  const test::CommandResult r =
      Ptm("register " + (dir / "gamma.json").string() + " -o " + out.string() + " --no-overlays");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json summary = ReadJson(out / "registration.json")["summary"];
  EXPECT_EQ(summary["input"], "gamma 2.2");
  EXPECT_EQ(summary["encoding_source"], "stated by the photographer");
  const Capture registered = ReadCapture(out / "capture.json");
  ASSERT_TRUE(registered.encoding);
  EXPECT_EQ(registered.encoding->Name(), "gamma 2.2");
  EXPECT_EQ(registered.encoding->source, "stated by the photographer");
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;  // The test agrees.
}

// sRGB photographs: their tags decide when the manifest says nothing (and the registered images
// keep the tag); without tags, the Lambertian test on the aligned images decides, and says so;
// a manifest that states linear against such images gets a warning, not a refusal.
TEST(ValidPixels, TheTagsOrElseTheTestDecideAndTheResultIsRecorded) {
  test::RegisterTempDir dir;
  const fs::path cap = Scene(dir, R"({"format": "png", "bit_depth": 8, "encoding": "srgb"})");
  Capture capture = ReadCapture(cap);
  capture.encoding.reset();
  WriteCapture(dir / "tagged.json", capture);
  ASSERT_EQ(Ptm("register " + (dir / "tagged.json").string() + " -o " + (dir / "t").string() +
                " -q --no-overlays")
                .code,
            0);
  const Capture tagged = ReadCapture(dir / "t/capture.json");
  ASSERT_TRUE(tagged.encoding);
  EXPECT_EQ(tagged.encoding->Name(), "srgb");
  EXPECT_EQ(tagged.encoding->source.rfind("file tags", 0), 0u) << tagged.encoding->source;
  const EncodingTag tag = ReadEncodingTag(dir / "t/images/img_003.png");
  ASSERT_TRUE(tag.encoding) << tag.evidence;
  EXPECT_EQ(tag.encoding->Name(), "srgb");

  for (const CaptureImage& im : capture.images)
    cv::imwrite(im.path.string(), cv::imread(im.path.string()));  // Untagged.
  const test::CommandResult tested = Ptm("register " + (dir / "tagged.json").string() + " -o " +
                                         (dir / "u").string() + " --no-overlays");
  ASSERT_EQ(tested.code, 0) << tested.output;
  const Capture untagged = ReadCapture(dir / "u/capture.json");
  ASSERT_TRUE(untagged.encoding);
  EXPECT_EQ(untagged.encoding->Name(), "srgb");
  EXPECT_EQ(untagged.encoding->source.rfind("Lambertian test on the registered coarse copies", 0),
            0u)
      << untagged.encoding->source;
  EXPECT_EQ(ReadJson(dir / "u/registration.json")["summary"]["encoding_source"],
            untagged.encoding->source);
  EXPECT_FALSE(ReadEncodingTag(dir / "u/images/img_003.png").encoding)
      << "a test's verdict is no file tag";

  capture.encoding = Encoding::Linear("stated");
  WriteCapture(dir / "wrong.json", capture);
  const test::CommandResult wrong = Ptm("register " + (dir / "wrong.json").string() + " -o " +
                                        (dir / "w").string() + " --no-overlays");
  EXPECT_EQ(wrong.code, 0) << wrong.output;
  EXPECT_NE(wrong.output.find("warning: the Lambertian test on the registered coarse copies"),
            std::string::npos)
      << wrong.output;
  EXPECT_NE(wrong.output.find("disagrees"), std::string::npos) << wrong.output;
  ASSERT_TRUE(ReadCapture(dir / "w/capture.json").encoding);
  EXPECT_EQ(ReadCapture(dir / "w/capture.json").encoding->Name(), "linear");  // Trusted, as stated.
}

}  // namespace
}  // namespace ptm
