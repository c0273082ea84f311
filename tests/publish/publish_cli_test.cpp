// `ptm publish` as a person runs it: bad input refused with exit 2 and nothing written, an
// existing folder kept unless --force, an interrupted export leaving no site behind, and the
// pipeline's PUBLISH=yes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "model/model_io.h"
#include "tests/render/gl_test_models.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

std::string Ptm(const std::string& args) { return std::string(PTM_BINARY) + " " + args + " 2>&1"; }

fs::path SmallModel(const test::TempDir& dir, int width = 96, int height = 64) {
  const fs::path path = dir / "m.exr";
  WriteNativeModel(path,
                   test::GlTestModel({Basis::kHsh9, Factoring::kRgb, 3}, width, height, 4, 0.05f));
  return path;
}

TEST(Command, WritesTheSiteWithTitleCreditAndLicence) {
  test::TempDir dir;
  const auto r = test::RunCommand(Ptm("publish " + SmallModel(dir).string() + " -o " +
                                      (dir / "site").string() +
                                      " --title 'A <b>coin</b>' --credit 'Photo: M. Curie' "
                                      "--license https://creativecommons.org/licenses/by/4.0/"));
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "site" / "index.html");
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("A &lt;b&gt;coin&lt;/b&gt;"), std::string::npos) << "escaped";
  EXPECT_EQ(page.find("<b>coin"), std::string::npos);
  EXPECT_NE(page.find("Photo: M. Curie"), std::string::npos);
  EXPECT_NE(page.find("href=\"https://creativecommons.org/licenses/by/4.0/\""), std::string::npos);
  EXPECT_NE(r.output.find("PSNR"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("http.server"), std::string::npos) << "says how to open it";
}

TEST(Command, UnreadableModelIsExitTwoAndWritesNothing) {
  test::TempDir dir;
  std::ofstream(dir / "junk.exr") << "not an exr";
  auto r = test::RunCommand(
      Ptm("publish " + (dir / "junk.exr").string() + " -o " + (dir / "site").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("junk.exr"), std::string::npos) << r.output;
  r = test::RunCommand(
      Ptm("publish " + (dir / "missing.ptm").string() + " -o " + (dir / "site").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "site"));
}

TEST(Command, UnsupportedContentIsExitTwoWithTheReasonAndWritesNothing) {
  test::TempDir dir;
  Model m = test::GlTestModel({Basis::kPtm, Factoring::kRgb, 3}, 80, 60, 4);
  m.coeffs[7] = 1e4f;  // A plane whose range no 8 bits hold.
  WriteNativeModel(dir / "wild.exr", m);
  const auto r = test::RunCommand(
      Ptm("publish " + (dir / "wild.exr").string() + " -o " + (dir / "site").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("wild.exr"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("8 bits"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "site"));
  for (const fs::directory_entry& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".site"), std::string::npos) << "left " << e.path();
}

TEST(Command, AnExistingNonEmptyFolderIsKeptUnlessForced) {
  test::TempDir dir;
  const fs::path model = SmallModel(dir);
  fs::create_directories(dir / "site");
  std::ofstream(dir / "site" / "precious.txt") << "keep me";
  auto r = test::RunCommand(Ptm("publish " + model.string() + " -o " + (dir / "site").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "site" / "precious.txt"));
  EXPECT_FALSE(fs::exists(dir / "site" / "index.html"));
  r = test::RunCommand(
      Ptm("publish " + model.string() + " -o " + (dir / "site").string() + " --force --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir / "site" / "precious.txt")) << "replaced whole";
  EXPECT_TRUE(fs::exists(dir / "site" / "index.html"));
  // An empty folder is taken as it is.
  fs::create_directories(dir / "empty");
  r = test::RunCommand(
      Ptm("publish " + model.string() + " -o " + (dir / "empty").string() + " --quiet"));
  EXPECT_EQ(r.code, 0) << r.output;
}

// The site is built in a hidden folder beside the target and renamed: a publish killed half
// way leaves no site (and the next run clears the dead one's folder).
TEST(Command, AnInterruptedExportLeavesNoSite) {
  test::TempDir dir;
  const fs::path model = SmallModel(dir, 1200, 1000);
  const fs::path site = dir / "site";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(PTM_BINARY, PTM_BINARY, "publish", model.c_str(), "-o", site.c_str(), "--quiet",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until tiles are being written in the temporary folder, then kill it.
  const fs::path temp_tiles = dir / (".site.publishing-" + std::to_string(pid)) / "planes_0_files";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool seen = false;
  while (std::chrono::steady_clock::now() < deadline && !(seen = fs::exists(temp_tiles)))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(seen) << "the export never started its tiles";
  ASSERT_TRUE(WIFSIGNALED(status)) << "it finished before the kill: make the model larger";
  EXPECT_FALSE(fs::exists(site)) << "a half site is in place";
  const auto r =
      test::RunCommand(Ptm("publish " + model.string() + " -o " + site.string() + " --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(site / "index.html"));
  EXPECT_FALSE(fs::exists(temp_tiles.parent_path())) << "the dead export's folder is cleared";
}

TEST(Pipeline, PublishYesAddsTheSiteToOut) {
  test::TempDir dir;
  constexpr const char* kScene = R"({"format":"ptmkit-scene","format_version":1,
    "image":{"width":64,"height":48},"seed":1,
    "surface":{"height_scale":1.0,"features":[{"type":"bump","center_px":[32,24],"sigma_px":8,"height_px":6}]},
    "albedo":{"color":[0.7,0.6,0.5]},
    "lights":{"type":"spiral","count":12,"min_elevation_deg":20,"max_elevation_deg":70}})";
  std::ofstream(dir / "scene.json") << kScene;
  auto r = test::RunCommand(Ptm("simulate " + (dir / "scene.json").string() + " -o " +
                                (dir / "cap").string() + " --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string make = std::string("make --no-print-directory -f ") + PTM_SOURCE_DIR +
                           "/apps/ptm-pipeline.mk PTM=" + PTM_BINARY +
                           " CAPTURE=" + (dir / "cap" / "capture.json").string() +
                           " OUT=" + (dir / "out").string() +
                           " RENDERS=side:az=0/el=30 PUBLISH=yes TITLE='Bump test' 2>&1";
  r = test::RunCommand(make);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"site/index.html", "site/model.json", "site/planes_0.dzi", "done"})
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / f)) << f << "\n" << r.output;
  std::ifstream in(dir / "out" / "site" / "index.html");
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("Bump test"), std::string::npos);
  r = test::RunCommand(make);
  EXPECT_NE(r.output.find("Nothing to be done"), std::string::npos) << r.output;
  r = test::RunCommand(make + " PUBLISH=maybe");
  EXPECT_NE(r.code, 0);
}

}  // namespace
}  // namespace ptm
