// `ptm register` end to end: --help, the files it writes, that `ptm fit` takes its manifest,
// --no-overlays with -q, exit codes and messages for bad input.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "register/registration_io.h"
#include "tests/register/register_test_util.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

test::CommandResult Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

TEST(Cli, HelpDescribesEveryOption) {
  const test::CommandResult r = Ptm("register --help");
  EXPECT_EQ(r.code, 0);
  for (const char* option :
       {"--output", "--reference", "--method", "--motion", "--representation", "--levels",
        "--ecc-iterations", "--detector", "--feature-motion", "--center", "--fix-center", "--loss",
        "--relit-iterations", "--relit-basis", "--relit-levels", "--relit-align", "--work-size",
        "--mask", "--interpolation", "--overlays", "--no-overlays", "--threads", "--quiet"})
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
  EXPECT_NE(Ptm("--help").output.find("register"), std::string::npos);
}

TEST(Cli, WritesRegisteredImagesManifestOverlaysThatFitTakes) {
  test::RegisterTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::TurntableScene(160, 120, 10, "\"max_deg\": 10", 58));
  const fs::path out = dir / "reg";
  const test::CommandResult r = Ptm("register " + cap.string() + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("10 ok"), std::string::npos) << r.output;
  for (const char* f : {"registration.json", "capture.json", "images/img_000.png", "images/img_009.png",
                        "overlays/contact_sheet.png", "overlays/004_img_004_checker.png",
                        "overlays/004_img_004_diff.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const cv::Mat original = cv::imread((dir / "sim/images/img_004.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat registered = cv::imread((out / "images/img_004.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(registered.type(), original.type());
  EXPECT_EQ(registered.size(), original.size());
  const RegistrationFile file = ReadRegistration(out / "registration.json");
  EXPECT_EQ(file.images.size(), 10u);
  EXPECT_TRUE(file.center_px);
  const Capture registered_capture = ReadCapture(out / "capture.json");
  EXPECT_TRUE(registered_capture.images[3].light_in_object);
  const test::CommandResult fit = Ptm("fit " + (out / "capture.json").string() + " -o " +
                                      (dir / "m.exr").string() + " -q");
  EXPECT_EQ(fit.code, 0) << fit.output;
  const test::CommandResult quiet = Ptm("register " + cap.string() + " -o " + (dir / "again").string() +
                                        " --no-overlays -q --method nominal");
  ASSERT_EQ(quiet.code, 0) << quiet.output;
  EXPECT_EQ(quiet.output, "");
  EXPECT_FALSE(fs::exists(dir / "again" / "overlays"));
}

TEST(Cli, BadInputExitsWithCode2AndUnknownMethodWith1) {
  test::RegisterTempDir dir;
  // 12 images: with one black, 11 remain for the relit model. With 7 (8 images) its
  // leave-one-out predictions swing from iteration to iteration, the images keep moving by up
  // to 1 px and the self-check rightly calls them suspect (exit 3).
  const fs::path cap = test::SimulateScene(dir.path(), test::TurntableScene(160, 120, 12, "\"max_deg\": 10", 58));
  const cv::Mat like = cv::imread((dir / "sim/images/img_000.png").string());
  cv::imwrite((dir / "sim/images/img_000.png").string(), cv::Mat::zeros(like.size(), like.type()));
  const test::CommandResult black = Ptm("register " + cap.string() + " -o " + (dir / "r").string() + " -q");
  EXPECT_EQ(black.code, 2) << black.output;
  EXPECT_NE(black.output.find("img_000.png"), std::string::npos) << black.output;
  EXPECT_FALSE(fs::exists(dir / "r" / "registration.json"));
  // Another reference: the black image fails, the rest are registered, exit 0.
  const test::CommandResult other =
      Ptm("register " + cap.string() + " -o " + (dir / "r2").string() + " -q --reference img_003.png");
  EXPECT_EQ(other.code, 0) << other.output;
  EXPECT_NE(other.output.find("img_000.png failed"), std::string::npos) << other.output;
  EXPECT_EQ(Ptm("register " + cap.string() + " -o " + (dir / "r3").string() + " --method magic").code, 1);
}

// One image whose nominal angle is 8 degrees off (beyond --max-nominal-gap, 3) cannot be
// placed right: it is suspect, named on stderr, left out of capture.json unless --keep-flagged;
// asking for every image ok (--min-ok-fraction 1) then exits 3 with the files written.
TEST(Cli, ASuspectImageIsLeftOutAndCanExit3) {
  test::RegisterTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::TurntableScene(200, 150, 16, "\"max_deg\": 15", 72));
  Capture capture = ReadCapture(cap);
  *capture.images[9].turntable_deg += 8;
  const fs::path off = dir / "sim" / "capture_off.json";
  WriteCapture(off, capture);
  const test::CommandResult strict =
      Ptm("register " + off.string() + " -o " + (dir / "a").string() + " --no-overlays --min-ok-fraction 1");
  EXPECT_EQ(strict.code, 3) << strict.output;
  EXPECT_NE(strict.output.find("img_009.png is suspect"), std::string::npos) << strict.output;
  EXPECT_NE(strict.output.find("15 of 16 images registered ok"), std::string::npos) << strict.output;
  ASSERT_TRUE(fs::exists(dir / "a" / "registration.json"));
  const Capture left_out = ReadCapture(dir / "a" / "capture.json");
  EXPECT_EQ(left_out.images.size(), 15u);
  for (const CaptureImage& im : left_out.images) EXPECT_NE(im.path.filename(), "img_009.png");
  EXPECT_EQ(ReadRegistration(dir / "a" / "registration.json").images[9].status, RegisterStatus::kSuspect);
  const test::CommandResult kept =
      Ptm("register " + off.string() + " -o " + (dir / "b").string() + " --no-overlays -q --keep-flagged");
  EXPECT_EQ(kept.code, 0) << kept.output;
  EXPECT_EQ(ReadCapture(dir / "b" / "capture.json").images.size(), 16u);
}

}  // namespace
}  // namespace ptm
