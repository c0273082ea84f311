// The seam between register and fit (issue 21): a turntable capture through `ptm register` and
// `ptm fit` with default options, against the same scene simulated unturned, on the pixels
// every registered image saw (register's masks/valid_common.png).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using Result = test::CommandResult;

Result Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

double MeanPsnr(const std::string& output) {
  const std::string key = "mean of the per-light PSNRs ";
  const size_t at = output.find(key);
  return at == std::string::npos ? -1 : std::stod(output.substr(at + key.size()));
}

std::string BasisOf(const fs::path& report) {
  std::ifstream in(report);
  return nlohmann::json::parse(in).at("basis").get<std::string>();
}

// samples/turntable_surround.json (40 images turned within +-25 degrees, no angles given, a
// static dark surround, a ball riding on the table) through a lens of 0.8 px blur, as every
// camera has: without one the simulator's renders alias at the checker's edges, and turning
// an aliased image back costs what no registration recovers. Before validity masks the fit
// took the pixels beyond each turned frame as data and fell to a lower basis. Now the same
// basis is chosen as for the unturned scene, and the held-out PSNR on the pixels every image
// saw is within 0.5 dB of it (the target).
TEST(TurntableChain, RegisteredFitMatchesTheUnturnedSceneWhereEveryImageSaw) {
  test::TempDir dir;
  const fs::path root = PTM_SOURCE_DIR;
  std::ifstream in(root / "samples/turntable_surround.json");
  nlohmann::json turned = nlohmann::json::parse(in);
  turned["blur"] = {{"sigma_px", 0.8}};
  nlohmann::json unturned = turned;
  unturned.erase("turntable");
  for (auto& sphere : unturned["spheres"]) sphere.erase("on_table");
  std::ofstream(dir.path() / "turned.json") << turned.dump();
  std::ofstream(dir.path() / "unturned.json") << unturned.dump();
  const std::string d = dir.path().string() + "/";
  for (const char* scene : {"turned", "unturned"})
    ASSERT_EQ(Ptm("simulate " + d + scene + ".json -o " + d + scene + " -q").code, 0) << scene;
  const Result reg = Ptm("register " + d + "turned/capture.json -o " + d + "reg -q");
  ASSERT_EQ(reg.code, 0) << reg.output;
  ASSERT_TRUE(fs::exists(d + "reg/valid_common.png"));
  ASSERT_EQ(
      Ptm("fit " + d + "reg/capture.json -o " + d + "reg.exr --report " + d + "reg.json -q").code,
      0);
  ASSERT_EQ(
      Ptm("fit " + d + "unturned/capture.json -o " + d + "flat.exr --report " + d + "flat.json -q")
          .code,
      0);
  EXPECT_EQ(BasisOf(d + "reg.json"), BasisOf(d + "flat.json"));
  const std::string mask = " --mask " + d + "reg/valid_common.png";
  const Result registered =
      Ptm("evaluate " + d + "reg.exr " + d + "turned/truth/heldout.lp" + mask);
  const Result flat = Ptm("evaluate " + d + "flat.exr " + d + "unturned/truth/heldout.lp" + mask);
  ASSERT_EQ(registered.code, 0) << registered.output;
  ASSERT_EQ(flat.code, 0) << flat.output;
  EXPECT_GE(MeanPsnr(registered.output), MeanPsnr(flat.output) - 0.5)
      << registered.output << flat.output;
}

}  // namespace
}  // namespace ptm
