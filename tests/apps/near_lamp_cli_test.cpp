// Issue 13 end to end, as a user runs it: the near_lamp sample (a lamp 2 image widths away,
// 10% flash jitter, two glossy balls) through `ptm lights` and `ptm fit` relights at distant
// held-out lights as well as the same scene photographed with distant lights of constant power
// does; one sphere says what it assumes; bad power options are refused with their exit codes.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

test::CommandResult Ptm(const std::string& args) { return test::RunCommand(std::string(PTM_BINARY) + " " + args); }

std::string Read(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

// The near_lamp sample with `drop` (a line of it) removed, simulated and run through
// `ptm lights`; returns the folder.
fs::path SimulateAndFindLights(const fs::path& dir, const std::string& name,
                               const std::vector<std::string>& drop,
                               std::string* lights_output = nullptr,
                               const std::string& sample = "samples/near_lamp.json") {
  std::string scene = Read(fs::path(PTM_SOURCE_DIR) / sample);
  for (const std::string& d : drop) {
    const size_t at = scene.find(d);
    EXPECT_NE(at, std::string::npos) << d;
    if (at != std::string::npos) scene.erase(at, d.size());
  }
  const fs::path out = dir / name;
  fs::create_directories(out);
  std::ofstream(out / "scene.json") << scene;
  auto r = Ptm("simulate " + (out / "scene.json").string() + " -o " + (out / "sim").string() + " -q");
  EXPECT_EQ(r.code, 0) << r.output;
  r = Ptm("lights " + (out / "sim/capture.json").string() + " -o " + (out / "lights").string() + " --no-overlays");
  EXPECT_EQ(r.code, 0) << r.output;
  if (lights_output) *lights_output = r.output;
  return out;
}

double HeldOutPsnr(const fs::path& d, const std::string& fit_options = "") {
  auto r = Ptm("fit " + (d / "lights/capture.json").string() + " -o " + (d / "m.exr").string() + " --report " +
               (d / "fit.json").string() + " " + fit_options + " -q");
  EXPECT_EQ(r.code, 0) << r.output;
  r = Ptm("evaluate " + (d / "m.exr").string() + " " + (d / "sim/truth/heldout.lp").string() + " --fit-gain --json " +
          (d / "eval.json").string());
  EXPECT_EQ(r.code, 0) << r.output;
  return nlohmann::json::parse(Read(d / "eval.json")).at("psnr_db").get<double>();
}

const std::string kNear = R"("near_lamp": {"distance_px": 800},)";
const std::string kFlash = R"("flash": {"power_sigma": 0.1},)";

// Issue 21: the same case on what a camera writes (samples/near_lamp_srgb.json: a highlight
// shoulder and the sRGB curve). The lamp's falloff and the flash powers divided code values
// before, and the capture read 25.1 dB against 49.9 for distant lights. The target is 1 dB
// (bench/near_lamp.sh with SCENE= measures -0.3 dB).
TEST(NearLampCli, OnSrgbPhotographsTheLampAndFlashAreDividedInLinearLight) {
  test::TempDir dir;
  const std::string sample = "samples/near_lamp_srgb.json";
  // The sample is JSON written by a program: its keys are spaced differently.
  std::string scene = Read(fs::path(PTM_SOURCE_DIR) / sample);
  const nlohmann::json parsed = nlohmann::json::parse(scene);
  ASSERT_TRUE(parsed.contains("near_lamp") && parsed.contains("flash"));
  nlohmann::json distant_scene = parsed;
  distant_scene.erase("near_lamp");
  distant_scene.erase("flash");
  fs::create_directories(dir.path() / "scenes");
  std::ofstream(dir.path() / "scenes/distant.json") << distant_scene.dump(1);
  const fs::path distant = SimulateAndFindLights(dir.path(), "distant", {}, nullptr,
                                                 (dir.path() / "scenes/distant.json").string());
  const fs::path near = SimulateAndFindLights(dir.path(), "near", {}, nullptr, sample);
  const double reference = HeldOutPsnr(distant);
  EXPECT_GT(HeldOutPsnr(near), reference - 1.0) << "distant " << reference;
  const nlohmann::json report = nlohmann::json::parse(Read(near / "fit.json"));
  EXPECT_EQ(report.at("encoding").at("name"), "srgb");
}

// The issue's target: within 0.5 dB (bench/near_lamp.sh measures the margin; the distant scene
// fits to 39.2 dB here). Before issue 13 the near capture fitted to 19.6 dB. A capture with
// spheres but steady lamps is fitted at power 1.
TEST(NearLampCli, ANearLampWithUnevenFlashRelightsLikeDistantLights) {
  test::TempDir dir;
  const fs::path distant = SimulateAndFindLights(dir.path(), "distant", {kNear, kFlash});
  const fs::path near = SimulateAndFindLights(dir.path(), "near", {});
  const double reference = HeldOutPsnr(distant);
  const double psnr = HeldOutPsnr(near);
  EXPECT_GT(psnr, reference - 0.5) << "distant " << reference;
  const nlohmann::json report = nlohmann::json::parse(Read(near / "fit.json"));
  EXPECT_EQ(report.at("power").at("source"), "spheres");
  EXPECT_GT(report.at("near_lamps").at("tiles").get<int>(), 1);
  // Without the power normalisation the jitter costs dB: the estimate is doing the work.
  EXPECT_LT(HeldOutPsnr(near, "--no-power-normalise"), psnr - 1.0);
  // The distant scene's lamps are steady: the spheres' estimate does not jitter beyond its
  // uncertainty, so it is not applied (a glossy ball's smooth leak, applied, cost a capture
  // like this 0.9 dB), and the report says why; the model is the one fitted without powers.
  const nlohmann::json steady = nlohmann::json::parse(Read(distant / "fit.json"));
  EXPECT_EQ(steady.at("power").at("source"), "none");
  EXPECT_NE(steady.at("power").value("note", "").find("does not jitter"), std::string::npos) << steady.at("power");
  EXPECT_EQ(steady.at("power").at("estimates").size(), 2u);  // The object's and the spheres'.
  EXPECT_NEAR(HeldOutPsnr(distant, "--no-power-normalise"), reference, 1e-9);
}

TEST(NearLampCli, OneSphereSaysTheLampsAreTakenAsDistant) {
  test::TempDir dir;
  std::string output;
  SimulateAndFindLights(dir.path(), "one", {",\n    {\"center_px\": [360, 40], \"radius_px\": 25}"}, &output);
  EXPECT_NE(output.find("one sphere gives each image a direction but no lamp position"), std::string::npos)
      << output;
}

TEST(NearLampCli, BadPowerOptionsAreRefusedNamingThem) {
  test::TempDir dir;
  const fs::path d = SimulateAndFindLights(dir.path(), "bad", {});
  const std::string fit = "fit " + (d / "lights/capture.json").string() + " -o " + (d / "x.exr").string() + " -q ";
  for (const std::string& bad : {std::string("--power reference"), std::string("--power sometimes"),
                                 std::string("--reference 1,2,3"), std::string("--reference 0,0,-4,5"),
                                 std::string("--tile-tolerance 0"), std::string("--dome-diameter -1")}) {
    const auto r = Ptm(fit + bad);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.output;
    EXPECT_FALSE(fs::exists(d / "x.exr")) << bad;
  }
  // A surface above a lamp is bad input (exit 2), naming the image.
  const auto above = Ptm(fit + "--surface-height 5000");
  EXPECT_EQ(above.code, 2) << above.output;
  EXPECT_NE(above.output.find("img_000.png: its lamp is not above the surface"), std::string::npos) << above.output;
  // A region that misses the image is bad input (exit 2), named.
  const auto r = Ptm(fit + "--reference 5000,5000,10,10");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("reference region"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "x.exr"));
}

}  // namespace
}  // namespace ptm
