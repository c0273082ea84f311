// apps/ptm-pipeline.mk, run with make as a person would: every stage's file appears, a second
// run does nothing, touching the manifest reruns what depends on it (and only that), a failing
// stage stops the run with no target left behind, and a batch of captures runs with -j.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "capture/manifest.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

// A tiny capture: 12 lights, 64x48, nothing but Lambertian shading.
constexpr const char* kScene = R"({"format":"ptmkit-scene","format_version":1,
  "image":{"width":64,"height":48},"seed":1,
  "surface":{"height_scale":1.0,"features":[{"type":"bump","center_px":[32,24],"sigma_px":8,"height_px":6}]},
  "albedo":{"color":[0.7,0.6,0.5]},
  "lights":{"type":"spiral","count":12,"min_elevation_deg":20,"max_elevation_deg":70}})";

std::string Make(const std::string& args) {
  return std::string("make --no-print-directory -f ") + PTM_SOURCE_DIR + "/apps/ptm-pipeline.mk PTM=" + PTM_BINARY +
         " " + args + " 2>&1";
}

fs::path Simulate(const test::TempDir& dir, const std::string& name) {
  std::ofstream(dir / (name + ".json")) << kScene;
  const auto r = test::RunCommand(std::string(PTM_BINARY) + " simulate " + (dir / (name + ".json")).string() +
                                  " -o " + (dir / name).string() + " --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  return dir / name / "capture.json";
}

TEST(Pipeline, BuildsEveryTargetThenDoesNothingThenRebuildsWhatTheManifestFeeds) {
  test::TempDir dir;
  const fs::path capture = Simulate(dir, "cap");
  const fs::path out = dir / "out";
  const std::string args = "CAPTURE=" + capture.string() + " OUT=" + out.string() + " RENDERS=side:az=0/el=30";
  auto r = test::RunCommand(Make(args));
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"model.exr", "model.ptm", "fit.json", "relit/side.png", "relit/normals.png", "done"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f << "\n" << r.output;
  EXPECT_FALSE(fs::exists(out / "register")) << "a manual capture is not registered under REGISTER=auto";

  r = test::RunCommand(Make(args));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("Nothing to be done"), std::string::npos) << r.output;

  // Touching the manifest reruns the fits and the renders, nothing else exists to rerun.
  const auto before = fs::last_write_time(out / "model.exr");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  fs::last_write_time(capture, fs::file_time_type::clock::now());
  r = test::RunCommand(Make(args));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_GT(fs::last_write_time(out / "model.exr"), before);
  EXPECT_NE(r.output.find(" render "), std::string::npos) << r.output;
}

TEST(Pipeline, FailingStageStopsTheRunAndLeavesNoTarget) {
  test::TempDir dir;
  std::ofstream(dir / "capture.json")
      << R"({"format":"ptmkit-capture","format_version":1,"images":[{"path":"missing.png"}]})";
  const fs::path out = dir / "out";
  const auto r = test::RunCommand(Make("CAPTURE=" + (dir / "capture.json").string() + " OUT=" + out.string()));
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("missing.png"), std::string::npos) << r.output;  // The stage's own message.
  EXPECT_FALSE(fs::exists(out / "model.exr"));
  EXPECT_FALSE(fs::exists(out / "done"));
}

TEST(Pipeline, BatchOfCapturesRunsSideBySide) {
  test::TempDir dir;
  const fs::path a = Simulate(dir, "a"), b = Simulate(dir, "b");
  const fs::path out = dir / "batch";
  const auto r = test::RunCommand(Make("-j2 CAPTURES=\"" + a.string() + " " + b.string() + "\" OUT=" + out.string() +
                                       " THREADS=1 RENDERS=side:az=0/el=30"));
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"a", "b"}) {
    EXPECT_TRUE(fs::is_regular_file(out / name / "model.exr")) << name << "\n" << r.output;
    EXPECT_TRUE(fs::is_regular_file(out / name / "done")) << name;
  }
}

// LIGHTS=auto (the default): a manifest without lights goes through `ptm lights` (the sphere
// in the images), one with lights does not; the run says which it chose.
TEST(Pipeline, LightsAutoRunsTheLightsStageWhenTheManifestHasNone) {
  test::TempDir dir;
  std::ofstream(dir / "sphere.json") << R"({"format":"ptmkit-scene","format_version":1,
    "image":{"width":96,"height":72},"seed":2,"albedo":{"color":[0.6,0.55,0.5]},
    "spheres":[{"center_px":[70,24],"radius_px":16}],
    "lights":{"type":"spiral","count":16,"min_elevation_deg":20,"max_elevation_deg":70}})";
  ASSERT_EQ(test::RunCommand(std::string(PTM_BINARY) + " simulate " + (dir / "sphere.json").string() +
                             " -o " + (dir / "sim").string() + " -q").code,
            0);
  Capture c = ReadCapture(dir / "sim" / "capture.json");
  for (CaptureImage& im : c.images) im.light_in_camera.reset(), im.light_in_object.reset();
  WriteCapture(dir / "sim" / "no_lights.json", c);
  const std::string common = " RENDERS=side:az=0/el=30 THREADS=1";
  auto r = test::RunCommand(Make("CAPTURE=" + (dir / "sim" / "no_lights.json").string() + " OUT=" +
                                 (dir / "a").string() + common));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("lights from the spheres"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_regular_file(dir / "a" / "lights" / "lights.json")) << r.output;
  EXPECT_TRUE(fs::is_regular_file(dir / "a" / "model.exr")) << r.output;
  r = test::RunCommand(Make("CAPTURE=" + (dir / "sim" / "capture.json").string() + " OUT=" +
                            (dir / "b").string() + common));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("lights from the manifest"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "b" / "lights")) << r.output;
}

TEST(Pipeline, RejectsUnknownSettings) {
  test::TempDir dir;
  const fs::path capture = Simulate(dir, "cap");
  const auto r = test::RunCommand(Make("CAPTURE=" + capture.string() + " OUT=" + (dir / "o").string() + " LIGHTS=moon"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("LIGHTS must be"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ptm
