// Bad capture inputs through the real `ptm` binary: damaged manifests, .lp files, photographs
// and scenes, mismatched photographs, and a light set too degenerate to fit. Each must exit
// 2 (bad input) or 3 (numerical failure) with a message naming the file, and leave no output.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "tests/hard_cases/bad_input_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using bad::ExpectRejected;
using bad::Q;
using nlohmann::json;

// One small capture (12x8, 12 lights, 8-bit PNG), simulated once for the suite; each case
// damages a copy of what it needs in a folder of its own.
class BadCaptureInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    std::ofstream(*dir_ / "scene.json") << R"({"format": "ptmkit-scene", "format_version": 1,
      "image": {"width": 12, "height": 8}, "lights": {"type": "spiral", "count": 12}})";
    const auto r =
        bad::Ptm("simulate " + Q(*dir_ / "scene.json") + " -o " + Q(*dir_ / "cap") + " -q");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }

  void SetUp() override {
    case_ = *dir_ / ("case_" + std::to_string(counter_++));
    fs::copy(*dir_ / "cap", case_, fs::copy_options::recursive);
  }
  fs::path Case(const std::string& name) const { return case_ / name; }
  fs::path Manifest() const { return Case("capture.json"); }
  fs::path Image(int i) const {
    char name[32];
    std::snprintf(name, sizeof(name), "images/img_%03d.png", i);
    return Case(name);
  }
  json ManifestJson() const { return json::parse(bad::ReadBytes(Manifest())); }
  void WriteManifest(const json& j) const { bad::WriteBytes(Manifest(), j.dump(1)); }

  // `ptm fit` of the case's manifest (or `input`) must fail naming `file`, writing nothing.
  void ExpectFitRejected(const fs::path& file, const std::string& problem = "", int code = 2,
                         const fs::path& input = {}, const std::string& options = "") const {
    const fs::path out = Case("out");
    ExpectRejected("fit " + Q(input.empty() ? Manifest() : input) + " -o " + Q(out / "m.exr") +
                       " --report " + Q(out / "fit.json") + options,
                   code, file, out, problem);
  }

  static test::TempDir* dir_;
  static int counter_;
  fs::path case_;
};
test::TempDir* BadCaptureInput::dir_ = nullptr;
int BadCaptureInput::counter_ = 0;

TEST_F(BadCaptureInput, TruncatedAndGarbageManifests) {
  const std::string good = bad::ReadBytes(Manifest());
  for (size_t cut : {size_t{0}, size_t{1}, good.size() / 3, good.size() - 3}) {
    bad::WriteBytes(Manifest(), good.substr(0, cut));
    ExpectFitRejected(Manifest(), "not valid JSON");
  }
  std::mt19937 rng(3);
  std::string noise(500, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  bad::WriteBytes(Manifest(), noise);
  ExpectFitRejected(Manifest());
  bad::WriteBytes(Manifest(), "[1, 2, 3]");
  ExpectFitRejected(Manifest(), "not a capture manifest");
}

TEST_F(BadCaptureInput, ManifestVersionsAndFieldsOfTheWrongKind) {
  const json good = ManifestJson();
  const auto expect = [&](const std::function<void(json&)>& damage, const std::string& problem) {
    json j = good;
    damage(j);
    WriteManifest(j);
    SCOPED_TRACE(j.dump().substr(0, 120));
    ExpectFitRejected(Manifest(), problem);
  };
  expect([](json& j) { j["format_version"] = 2; }, "format_version 2 is not supported");
  expect([](json& j) { j["format_version"] = 0; }, "format_version 0 is not supported");
  // 2^32 + 1 is not version 1 (it was, converted to int).
  expect([](json& j) { j["format_version"] = 4294967297ll; },
         "format_version 4294967297 is not supported");
  expect([](json& j) { j["format_version"] = 1.5; }, "format_version");
  expect([](json& j) { j["format"] = 5; },
         "not a capture manifest");  // Was a bare JSON type error.
  expect([](json& j) { j["kind"] = 7; }, "'kind' must be a string");
  expect([](json& j) { j["kind"] = "orbit"; }, "unknown kind 'orbit'");
  expect([](json& j) { j["notes"] = json::array(); }, "'notes' must be a string");
  expect([](json& j) { j["images"] = json::array(); }, "non-empty array");
  expect([](json& j) { j["images"][3].erase("path"); }, "images[3]: needs a \"path\"");
  expect([](json& j) { j["images"][3]["path"] = ""; }, "images[3]: needs a \"path\"");
  expect([](json& j) { j["images"][2]["light_in_camera"] = {1, 2}; }, "images[2].light_in_camera");
  expect([](json& j) { j["images"][2]["light_in_object"] = {0, 0, 0}; }, "zero or not finite");
  expect([](json& j) { j["images"][2]["turntable_deg"] = "ninety"; },
         "'turntable_deg' must be a number");
  expect(
      [](json& j) {
        j["spheres"] = {{{"center_px", {"a", "b"}}, {"radius_px", 3}}};
      },
      "sphere hint");
  expect(
      [](json& j) {
        j["spheres"] = {{{"center_px", {1, 2}}, {"radius_px", -3}}};
      },
      "sphere hint");
  expect(
      [](json& j) {  // A turntable capture whose lights are still in the camera frame.
        j["kind"] = "turntable";
        for (json& im : j["images"]) im.erase("light_in_object");
      },
      "run `ptm register` first");
}

TEST_F(BadCaptureInput, MissingCorruptAndMismatchedPhotographs) {
  fs::remove(Image(4));
  ExpectFitRejected(Image(4), "not found");
  SetUp();
  bad::WriteBytes(Image(5), bad::ReadBytes(Image(5)).substr(0, 60));  // Truncated inside the data.
  ExpectFitRejected(Image(5));
  SetUp();
  bad::WriteBytes(Image(6), "GIF89a garbage");
  ExpectFitRejected(Image(6));
  SetUp();
  cv::imwrite(Image(7).string(), cv::Mat(8, 10, CV_8UC3, cv::Scalar(9, 9, 9)));
  ExpectFitRejected(Image(7), "10x8");
  SetUp();
  cv::imwrite(Image(8).string(), cv::Mat(8, 12, CV_16UC3, cv::Scalar(9, 9, 9)));
  ExpectFitRejected(Image(8));
  SetUp();
  cv::imwrite(Image(9).string(), cv::Mat(8, 12, CV_8UC1, cv::Scalar(9)));
  ExpectFitRejected(Image(9));
  // A photograph that is an OpenEXR file cut short, listed in the manifest.
  SetUp();
  bad::WriteBytes(Case("images/cut.exr"), std::string("\x76\x2f\x31\x01\x02\0\0\0channels\0", 17));
  json j = ManifestJson();
  j["images"][0]["path"] = "images/cut.exr";
  WriteManifest(j);
  ExpectFitRejected(Case("images/cut.exr"));
  // A 700-byte JPEG whose header claims 4000x4000: refused, not decoded into 48 MB of grey.
  SetUp();
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar(50, 90, 130)), jpeg);
  for (size_t i = 0; i + 9 < jpeg.size(); ++i)
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xC0) {  // Start of frame: height, width at +5, +7.
      jpeg[i + 5] = jpeg[i + 7] = 4000 >> 8;
      jpeg[i + 6] = jpeg[i + 8] = 4000 & 0xFF;
      break;
    }
  bad::WriteBytes(Case("images/forged.jpg"), std::string(jpeg.begin(), jpeg.end()));
  ExpectRejected("capture " + Q(Case("images")) + " -o " + Q(Case("out/capture.json")), 2,
                 Case("images/forged.jpg"), Case("out"), "cannot be held in");
  // `ptm capture` names the odd one out too and writes no manifest.
  SetUp();
  cv::imwrite(Image(2).string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  ExpectRejected("capture " + Q(Case("images")) + " -o " + Q(Case("out/capture.json")), 2, Image(2),
                 Case("out"));
}

TEST_F(BadCaptureInput, DamagedLpFiles) {
  const fs::path lp = Case("images/lights.lp");
  const std::string good = bad::ReadBytes(Case("truth/lights_object.lp"));
  const auto expect = [&](const std::string& text, const std::string& problem) {
    SCOPED_TRACE(text.substr(0, 80));
    bad::WriteBytes(lp, text);
    ExpectFitRejected(lp, problem, 2, lp);
    ExpectRejected(
        "capture " + Q(Case("images")) + " --lp " + Q(lp) + " -o " + Q(Case("out/c.json")), 2, lp,
        Case("out"), problem);
  };
  size_t seventh_line = 0;
  for (int i = 0; i < 7; ++i) seventh_line = good.find('\n', seventh_line) + 1;
  expect(good.substr(0, seventh_line), "12 lights but 6");  // Truncated: fewer lines than counted.
  expect(good.substr(0, seventh_line + 5), "expected '<image> <x> <y> <z>'");  // Inside a line.
  expect("", "empty light-position file");
  std::mt19937 rng(4);
  std::string noise(300, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  expect(noise, "number of lights");
  expect("0\n", "number of lights");
  expect("1000000000\nimg_000.png 0 0 1\n", "number of lights");
  expect("2.5\nimg_000.png 0 0 1\n", "number of lights");
  expect("1\nimg_000.png 0 0 0\n", "zero or not finite");
  expect("1\nimg_000.png nan 0 1\n", "expected '<image> <x> <y> <z>'");
  expect("1\nimg_000.png 1e400 0 1\n", "expected '<image> <x> <y> <z>'");
  expect("1\nimg_000.png 0 1\n", "expected '<image> <x> <y> <z>'");
  expect("1\nimg_000.png 0 0 1\nimg_001.png 0 0 1\n", "more light lines than the count");
  expect("1\nnowhere.png 0 0 1\n", "nowhere.png");
}

TEST_F(BadCaptureInput, DamagedScenes) {
  const fs::path scene = Case("scene.json");
  for (const std::string& text :
       {std::string(
            R"({"format": "ptmkit-scene", "format_version": 2, "image": {"width": 4, "height": 4},
                        "lights": {"type": "spiral", "count": 4}})"),
        std::string(R"({"format": "ptmkit-scene", "format_version": 18446744073709551615})"),
        std::string(
            R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": 4, "height": 4},
                        "lights": {"type": "spiral", "count": 18446744073709551615}})"),
        std::string(R"({"format": "ptmkit-scene", "format_version": 1, "image": {"wid)"),
        std::string("\x89PNG\r\n\x1a\n garbage", 17)}) {
    bad::WriteBytes(scene, text);
    ExpectRejected("simulate " + Q(scene) + " -o " + Q(Case("out")), 2, scene, Case("out"));
  }
}

// A light set the fit cannot trust (twelve lamps within a degree of one direction) with
// --fail-ill-conditioned: exit 3 naming the problem, no model, no report, no temporary file.
TEST_F(BadCaptureInput, IllConditionedLightsExitThree) {
  json j = ManifestJson();
  for (size_t i = 0; i < j["images"].size(); ++i) {
    const json light = {0.3 + 0.002 * static_cast<double>(i % 4),
                        0.4 + 0.002 * static_cast<double>(i / 4), 0.866};
    j["images"][i]["light_in_camera"] = light;
    j["images"][i]["light_in_object"] = light;
  }
  WriteManifest(j);
  const fs::path out = Case("out");
  const auto r = bad::Ptm("fit " + Q(Manifest()) + " -o " + Q(out / "m.ptm") + " --report " +
                          Q(out / "fit.json") + " --fail-ill-conditioned");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find(Manifest().string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ill-conditioned"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("condition number"), std::string::npos) << r.output;
  for (const fs::path& f : bad::FilesUnder(out)) ADD_FAILURE() << "left behind: " << f;
}

}  // namespace
}  // namespace ptm
