// Regression tests for what the fuzzers (tests/fuzz) and the bad-input suite found in the
// readers, at the library level: each input is the smallest form of a finding, and must be
// rejected with an InputError naming the file, never accepted as garbage or thrown as a bare
// library exception.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <sstream>

#include "capture/base/error.h"
#include "model/model_io.h"
#include "model/rti_format.h"
#include "lights/lights_io.h"
#include "tests/hard_cases/bad_input_util.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

template <typename F>
void ExpectInputError(F&& read, const std::string& source, const std::string& problem) {
  try {
    read();
    ADD_FAILURE() << "accepted; expected: " << problem;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(source), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

std::string Float(float v) {
  const uint32_t bits = std::bit_cast<uint32_t>(v);
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((bits >> (8 * i)) & 0xFF);
  return s;
}

// fuzz_rti: finite scale and bias (3e38 each) whose sum overflows float: the model held
// infinite coefficients.
TEST(ParserRegressions, RtiScaleAndBiasBeyondFloatRange) {
  std::string rti = "#HSH1.2\n3\n1 1 3\n4 2 1\n";
  for (int k = 0; k < 4; ++k) rti += Float(k == 2 ? 3e38f : 1.0f);
  for (int k = 0; k < 4; ++k) rti += Float(k == 2 ? 3e38f : 0.0f);
  rti += std::string(12, '\xFF');
  std::istringstream in(rti);
  ExpectInputError([&] { ReadRti(in, "overflow.rti", rti.size()); }, "overflow.rti",
                   "beyond float range");
}

// lights.json entries of the wrong JSON type escaped as nlohmann type errors that named no file;
// a version of 2^32 + 1 was read as version 1.
TEST(ParserRegressions, LightsJsonOfTheWrongTypes) {
  test::TempDir dir;
  const fs::path path = dir / "lights.json";
  const auto expect = [&](const std::string& text, const std::string& problem) {
    SCOPED_TRACE(text);
    bad::WriteBytes(path, text);
    ExpectInputError([&] { ReadLightsJson(path); }, path.string(), problem);
  };
  expect(R"({"format": 1, "format_version": 1, "images": []})", "not a lights file");
  expect(R"({"format": "ptmkit-lights", "format_version": 4294967297, "images": []})",
         "format_version 4294967297");
  expect(R"({"format": "ptmkit-lights", "format_version": 1, "images": [7]})",
         "images[0]: must be an object");
  expect(
      R"({"format": "ptmkit-lights", "format_version": 1, "images": [{"path": 3, "status": "ok"}]})",
      "images[0]: must be an object with a \"path\" string");
  bad::WriteBytes(path, R"({"format": "ptmkit-lights", "format_version": 1,
                            "images": [{"path": "a.png", "status": "ok", "light_in_camera": [0, 0, 1]}]})");
  EXPECT_EQ(ReadLightsJson(path).images.size(), 1u);
}

// A native model whose data window does not start at column 0 (OpenEXR allows any origin) reads
// back the same model: the slices are anchored at the window (Slice::Make), not at a pointer
// moved before the buffer, which was pointer overflow.
TEST(ParserRegressions, NativeModelWithAShiftedDataWindow) {
  test::TempDir dir;
  const Model m = test::RandomModel(5, 3, Basis::kHsh4, Factoring::kMalzbender, 2);
  WriteNativeModel(dir / "m.exr", m);
  std::string exr = bad::ReadBytes(dir / "m.exr");
  const std::string key("dataWindow\0box2i\0", 17);
  const size_t at = exr.find(key);
  ASSERT_NE(at, std::string::npos);
  const int32_t window[4] = {-7, 0, -7 + m.width - 1, m.height - 1};  // Scanlines keep their y.
  std::memcpy(exr.data() + at + key.size() + 4, window, sizeof(window));
  bad::WriteBytes(dir / "shifted.exr", exr);
  const Model back = ReadNativeModel(dir / "shifted.exr");
  EXPECT_EQ(back.width, m.width);
  EXPECT_TRUE(back.coeffs == m.coeffs);
  EXPECT_TRUE(back.chroma == m.chroma);
}

}  // namespace
}  // namespace ptm
