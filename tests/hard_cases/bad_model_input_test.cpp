// Bad model files through the real `ptm` binary: truncated, oversized, garbage and unknown
// versions of .ptm, .rti and native .exr models, given to `ptm render`, `ptm info` and
// `ptm evaluate`. Each must exit 2 with a message naming the file, and leave no output behind.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "capture/codecs/image_io.h"
#include "tests/hard_cases/bad_input_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using bad::ExpectRejected;
using bad::Q;

// One small capture and a model of every kind, fitted once for the whole suite.
class BadModelInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    std::ofstream(*dir_ / "scene.json") << R"({"format": "ptmkit-scene", "format_version": 1,
      "image": {"width": 12, "height": 8}, "lights": {"type": "spiral", "count": 12}})";
    ASSERT_EQ(
        bad::Ptm("simulate " + Q(*dir_ / "scene.json") + " -o " + Q(*dir_ / "cap") + " -q").code,
        0);
    for (const std::string& model : Models()) {
      const std::string extra = model == "lrgb.ptm" ? " --format lrgb"
                                : model == "m.rti"  ? " --basis hsh9"
                                                    : "";
      const auto r = bad::Ptm("fit " + Q(*dir_ / "cap/capture.json") + " -o " + Q(*dir_ / model) +
                              extra + " -q");
      ASSERT_EQ(r.code, 0) << r.output;
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::vector<std::string> Models() { return {"lrgb.ptm", "rgb.ptm", "m.rti", "m.exr"}; }

  fs::path Path(const std::string& name) const { return *dir_ / name; }
  fs::path Out() const { return *dir_ / ("out_" + std::to_string(counter_++)); }
  std::string Bytes(const std::string& model) const { return bad::ReadBytes(Path(model)); }

  // A damaged model must be rejected by every command that reads models.
  void ExpectModelRejected(const fs::path& model, const std::string& problem = "") const {
    const fs::path out = Out();
    ExpectRejected("render " + Q(model) + " --light 0,0,1 -o " + Q(out / "r.png"), 2, model, out,
                   problem);
    ExpectRejected("info " + Q(model), 2, model, out, problem);
    ExpectRejected("evaluate " + Q(model) + " " + Q(Path("cap/truth/lights_object.lp")) +
                       " --json " + Q(out / "e.json"),
                   2, model, out, problem);
  }

  static test::TempDir* dir_;
  static int counter_;
};
test::TempDir* BadModelInput::dir_ = nullptr;
int BadModelInput::counter_ = 0;

TEST_F(BadModelInput, TruncatedModelsAtEveryPart) {
  for (const std::string& model : Models()) {
    const std::string bytes = Bytes(model);
    const std::string ext = fs::path(model).extension().string();
    // Inside the header, at its end, inside the data and one byte short.
    for (size_t cut : {size_t{0}, size_t{5}, size_t{40}, bytes.size() / 2, bytes.size() - 1}) {
      SCOPED_TRACE(model + " cut at " + std::to_string(cut));
      const fs::path damaged = Path("cut" + ext);
      bad::WriteBytes(damaged, bytes.substr(0, cut));
      ExpectModelRejected(damaged);
    }
  }
}

TEST_F(BadModelInput, GarbageWithAModelsExtension) {
  std::mt19937 rng(5);
  std::string noise(3000, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  for (const std::string ext : {".ptm", ".rti", ".exr"}) {
    const fs::path damaged = Path("garbage" + ext);
    bad::WriteBytes(damaged, noise);
    ExpectModelRejected(damaged);
    // A good file of another kind under this extension.
    bad::WriteBytes(damaged, Bytes(ext == ".exr" ? "m.rti" : "m.exr"));
    ExpectModelRejected(damaged);
  }
  // Every byte of a good file's data flipped: decodes to other numbers (fine) or is rejected,
  // never a crash; the header flipped is always rejected.
  const std::string good = Bytes("m.exr");
  std::string flipped = good;
  for (size_t i = 0; i < 64; ++i) flipped[i] = static_cast<char>(~flipped[i]);
  bad::WriteBytes(Path("flipped.exr"), flipped);
  ExpectModelRejected(Path("flipped.exr"));
}

// Headers that claim far more pixels than the file holds are refused before anything that
// size is allocated.
TEST_F(BadModelInput, OversizedHeaders) {
  bad::WriteBytes(
      Path("huge.ptm"),
      "PTM_1.2\nPTM_FORMAT_LRGB\n60000\n60000\n1 1 1 1 1 1\n0 0 0 0 0 0\n" + std::string(100, 'x'));
  ExpectModelRejected(Path("huge.ptm"), "truncated");
  bad::WriteBytes(Path("huge_jpeg.ptm"),
                  "PTM_1.2\nPTM_FORMAT_JPEG_LRGB\n30000\n30000\n1 1 1 1 1 1\n0 0 0 0 0 0\n90\n"
                  "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 1 2 3 4 5 6 7 8\n"
                  "-1 -1 -1 -1 -1 -1 -1 -1 -1\n9 9 9 9 9 9 9 9 9\n0 0 0 0 0 0 0 0 0\n" +
                      std::string(81, 'x'));
  ExpectModelRejected(Path("huge_jpeg.ptm"), "compressed bytes cannot hold");
  bad::WriteBytes(Path("huge.rti"), "#HSH1.2\n3\n100000 100000 3\n9 2 1\n" + std::string(100, 'x'));
  ExpectModelRejected(Path("huge.rti"), "truncated");
  // The native model's data window stretched to 2^21 x 8 pixels: the same single block of
  // scanlines, so OpenEXR opens it, and a 1.2 GB model claimed by a 1 KB file.
  std::string exr = Bytes("m.exr");
  const std::string key("dataWindow\0box2i\0", 17);
  const size_t at = exr.find(key);
  ASSERT_NE(at, std::string::npos);
  const int32_t window[4] = {0, 0, (1 << 21) - 1, 7};
  std::memcpy(exr.data() + at + key.size() + 4, window, sizeof(window));  // After the size field.
  bad::WriteBytes(Path("huge.exr"), exr);
  ExpectModelRejected(Path("huge.exr"), "needs more data than the file can hold");
}

TEST_F(BadModelInput, UnknownFormatsAndVersions) {
  std::string ptm = Bytes("lrgb.ptm");
  ptm.replace(0, 7, "PTM_1.3");
  bad::WriteBytes(Path("v13.ptm"), ptm);
  ExpectModelRejected(Path("v13.ptm"), "not a PTM file");
  bad::WriteBytes(Path("lut.ptm"), "PTM_1.2\nPTM_FORMAT_PTM_LUT\n4\n4\n1 1 1 1 1 1\n0 0 0 0 0 0\n");
  ExpectModelRejected(Path("lut.ptm"), "PTM_FORMAT_PTM_LUT is not supported");
  std::string rti = Bytes("m.rti");
  rti.replace(rti.find("\r\n3\r\n"), 5, "\r\n2\r\n");  // Type 2: spherical harmonics.
  bad::WriteBytes(Path("sh.rti"), rti);
  ExpectModelRejected(Path("sh.rti"), "RTI type 2 is not supported");
  // The native model's format_version attribute raised to 2.
  std::string exr = Bytes("m.exr");
  const std::string key("ptmkit.format_version\0int\0", 26);
  const size_t at = exr.find(key);
  ASSERT_NE(at, std::string::npos);
  exr[at + key.size() + 4] = 2;  // Little-endian int after the 4-byte size field.
  bad::WriteBytes(Path("v2.exr"), exr);
  ExpectModelRejected(Path("v2.exr"), "format_version 2 is not supported");
  // An OpenEXR photograph is not a model (`ptm info` describes it as the image it is).
  WriteExrImage(Path("photo.exr"), cv::Mat(4, 4, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)));
  const fs::path out = Out();
  ExpectRejected("render " + Q(Path("photo.exr")) + " --light 0,0,1 -o " + Q(out / "r.png"), 2,
                 Path("photo.exr"), out, "not a ptmkit model");
}

TEST_F(BadModelInput, MissingModelAndUnknownExtension) {
  ExpectModelRejected(Path("absent.exr"));
  bad::WriteBytes(Path("model.txt"), Bytes("m.exr"));
  const fs::path out = Out();
  ExpectRejected("render " + Q(Path("model.txt")) + " --light 0,0,1 -o " + Q(out / "r.png"), 2,
                 Path("model.txt"), out, "unknown model extension");
}

}  // namespace
}  // namespace ptm
