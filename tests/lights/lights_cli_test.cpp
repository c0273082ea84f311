// `ptm lights` end to end: --help, the files it writes and that `ptm fit` takes its manifest,
// --no-overlays, and exit code 2 with a clear message when there is no sphere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "tests/lights/lights_test_util.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

using Result = test::CommandResult;

Result Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

const char* kSpiral =
    R"({"type": "spiral", "count": 16, "min_elevation_deg": 15, "max_elevation_deg": 75})";

TEST(LightsCli, HelpDescribesEveryOption) {
  const Result r = Ptm("lights --help");
  EXPECT_EQ(r.code, 0);
  for (const char* option :
       {"--output", "--detect", "--region", "--no-refine", "--loss", "--overlays", "--no-overlays",
        "--keep-flagged", "--max-spheres", "--min-radius", "--quiet", "--threads"})
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
}

TEST(LightsCli, WritesLightsThatFitTakes) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(
      dir.path(), test::SphereScene(kSpiral, R"({"center_px": [60, 45], "radius_px": 30})"));
  const Result r = Ptm("lights " + cap.string() + " -o " + (dir / "lights").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("16 ok"), std::string::npos) << r.output;
  for (const char* f : {"lights.json", "lights.lp", "capture.json", "overlays/polar.png",
                        "overlays/contact_sheet.png"})
    EXPECT_TRUE(fs::exists(dir / "lights" / f)) << f;
  const Result fit = Ptm("fit " + (dir / "lights" / "capture.json").string() + " -o " +
                         (dir / "m.exr").string() + " -q");
  EXPECT_EQ(fit.code, 0) << fit.output;
  const Result quiet =
      Ptm("lights " + cap.string() + " -o " + (dir / "again").string() + " --no-overlays -q");
  ASSERT_EQ(quiet.code, 0) << quiet.output;
  // Quiet: nothing but the warning one sphere always gives (no lamp position).
  EXPECT_EQ(quiet.output.find("lights: warning: one sphere gives each image a direction"), 0u)
      << quiet.output;
  EXPECT_EQ(std::count(quiet.output.begin(), quiet.output.end(), '\n'), 1) << quiet.output;
  EXPECT_FALSE(fs::exists(dir / "again" / "overlays"));
}

TEST(LightsCli, NoSphereExitsWithCode2AndSaysWhatToDo) {
  test::LightsTempDir dir;
  const fs::path cap = test::SimulateScene(dir.path(), test::SphereScene(kSpiral, ""));
  const Result r = Ptm("lights " + cap.string() + " -o " + (dir / "lights").string() + " -q");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no glossy sphere found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--region"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "lights" / "lights.json"));
}

TEST(LightsCli, BadOptionsAreUsageErrors) {
  test::LightsTempDir dir;
  EXPECT_EQ(Ptm("lights x.json -o " + (dir / "o").string() + " --loss cubic").code, 1);
  EXPECT_EQ(Ptm("lights x.json -o " + (dir / "o").string() + " --region 1,2,3").code, 1);
  EXPECT_EQ(Ptm("lights " + (dir / "missing.json").string() + " -o " + (dir / "o").string()).code,
            2);
}

}  // namespace
}  // namespace ptm
