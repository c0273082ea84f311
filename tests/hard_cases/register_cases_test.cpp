// The register stage's hard case: a textureless image to register, through the real `ptm`
// binary. A textureless reference is an error naming it (exit 2, nothing written); a textureless
// image among textured ones is reported failed, with the reason, and left out of the outputs.
// Skipped, saying why, where this `ptm` has no `register` subcommand.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/hard_cases/bad_input_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using bad::Q;

bool HasRegister() { return bad::Ptm("register --help").code == 0; }

// A 64x48 manual capture of 8 lights: textured (albedo noise and a bump) or perfectly flat.
fs::path SimulateCapture(const fs::path& dir, bool textured) {
  const std::string texture =
      textured
          ? R"(, "surface": {"features": [{"type": "bump", "center_px": [30, 22], "sigma_px": 7, "height_px": 5}]},
           "albedo": {"color": [0.5, 0.5, 0.5], "noise": {"amplitude": 0.3, "scale_px": 4}})"
          : R"(, "albedo": {"color": [0.5, 0.5, 0.5]})";
  std::ofstream(dir / "scene.json") << R"({"format": "ptmkit-scene", "format_version": 1,
    "image": {"width": 64, "height": 48}, "seed": 4, "lights": {"type": "spiral", "count": 8,
    "min_elevation_deg": 40, "max_elevation_deg": 80})"
                                    << texture << "}";
  const auto r = bad::Ptm("simulate " + Q(dir / "scene.json") + " -o " + Q(dir / "cap") + " -q");
  EXPECT_EQ(r.code, 0) << r.output;
  return dir / "cap" / "capture.json";
}

TEST(RegisterHardCases, TexturelessReferenceIsAnErrorNamingIt) {
  if (!HasRegister())
    GTEST_SKIP() << "this ptm has no `register` subcommand (the register stage is not built)";
  test::TempDir dir;
  const fs::path capture = SimulateCapture(dir.path(), false);
  const fs::path reference = dir.path() / "cap" / "images" / "img_000.png";
  bad::ExpectRejected("register " + Q(capture) + " -o " + Q(dir / "out") + " -q", 2, reference,
                      dir / "out", "textureless");
}

TEST(RegisterHardCases, TexturelessImageAmongTexturedOnesIsLeftOut) {
  if (!HasRegister())
    GTEST_SKIP() << "this ptm has no `register` subcommand (the register stage is not built)";
  test::TempDir dir;
  const fs::path capture = SimulateCapture(dir.path(), true);
  // Precondition: the capture as simulated registers; a failure here is the stage's, not the
  // textureless image's.
  const auto intact = bad::Ptm("register " + Q(capture) + " -o " + Q(dir / "intact") + " -q");
  ASSERT_EQ(intact.code, 0) << "the textured capture itself does not register: " << intact.output;
  const fs::path blank = dir.path() / "cap" / "images" / "img_005.png";
  cv::imwrite(blank.string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(120, 120, 120)));
  const auto r = bad::Ptm("register " + Q(capture) + " -o " + Q(dir / "out") + " -q");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json registration =
      nlohmann::json::parse(bad::ReadBytes(dir / "out" / "registration.json"));
  int failed = 0;
  for (const nlohmann::json& im : registration.at("images")) {
    const bool is_blank = im.dump().find("img_005.png") != std::string::npos;
    EXPECT_EQ(im.at("status") == "failed", is_blank) << im.dump();
    if (is_blank) {
      ++failed;
      EXPECT_NE(im.value("reason", "").find("textureless"), std::string::npos) << im.dump();
    }
  }
  EXPECT_EQ(failed, 1);
  const std::string manifest = bad::ReadBytes(dir / "out" / "capture.json");
  EXPECT_EQ(manifest.find("img_005"), std::string::npos)
      << "the failed image is still in the manifest";
  EXPECT_NE(manifest.find("img_004"), std::string::npos);
}

}  // namespace
}  // namespace ptm
