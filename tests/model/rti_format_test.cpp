// .rti (HSH) reading and writing (model/rti_format.h, formats.md): round trips with 4, 9 and 16
// terms, hand-built files with known values, and bad input of every kind.
#include "model/rti_format.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "capture/base/error.h"

namespace ptm {
namespace {

namespace fs = std::filesystem;

Model ReadBytes(const std::string& bytes, const std::string& name = "test.rti") {
  std::istringstream in(bytes);
  return ReadRti(in, name, bytes.size());
}

std::string WriteToString(const Model& m) {
  std::ostringstream out;
  WriteRti(out, m);
  return out.str();
}

void ExpectRejected(const std::string& bytes, const std::string& expect = "") {
  try {
    ReadBytes(bytes, "bad.rti");
    ADD_FAILURE() << "accepted: " << bytes.substr(0, 80);
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bad.rti"), std::string::npos) << message;
    EXPECT_NE(message.find(expect), std::string::npos) << message << " lacks '" << expect << "'";
  }
}

std::string Floats(const std::vector<float>& values) {  // Little endian.
  std::string s;
  for (float v : values) {
    const uint32_t bits = std::bit_cast<uint32_t>(v);
    for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>(bits >> (8 * i)));
  }
  return s;
}

float FloatAt(const std::string& s, size_t at) {
  uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= uint32_t{static_cast<uint8_t>(s[at + i])} << (8 * i);
  return std::bit_cast<float>(bits);
}

Model RandomHshModel(int w, int h, Basis basis, unsigned seed) {
  Model m;
  m.width = w, m.height = h, m.basis = basis, m.factoring = Factoring::kRgb, m.channels = 3;
  m.Allocate();
  std::mt19937 rng(seed);
  for (size_t i = 0; i < m.coeffs.size(); ++i) {
    const bool dc = i % m.Terms() == 0;  // The constant term carries the mean level.
    m.coeffs[i] = std::uniform_real_distribution<float>(dc ? 0.0f : -0.4f, dc ? 2.5f : 0.4f)(rng);
  }
  return m;
}

// ---- round trips -----------------------------------------------------------------------------

// The writer rounds each value to the nearest of 256 levels between bias and bias + scale:
// |error| <= 0.5 scale / 255 per term, so a render moves by at most sum_k 0.5 scale_k |w_k| / 255.
constexpr double kHalfLevel = 0.5 / 255;
// Float storage and evaluation, and the one-ulp choice of scale: a few ulps of values near 1.
constexpr double kFloatSlack = 1e-5;

class RtiRoundTrip : public ::testing::TestWithParam<Basis> {};

TEST_P(RtiRoundTrip, RendersWithinQuantisationBoundAndRewritesIdentically) {
  const Model m = RandomHshModel(9, 6, GetParam(), 11);
  const std::string file = WriteToString(m);
  const Model back = ReadBytes(file);
  ASSERT_EQ(back.basis, GetParam());
  EXPECT_EQ(back.factoring, Factoring::kRgb);
  EXPECT_EQ(back.value_max, 255.0);
  const int terms = m.Terms();
  const size_t floats_at = file.size() - m.Pixels() * 3 * terms - 8 * terms;
  for (const Eigen::Vector3d& light : std::vector<Eigen::Vector3d>{
           {0, 0, 1}, {0.5, 0.3, 0.812404}, {-0.6, -0.6, 0.52915}, {0.0, 0.995, 0.0998749}}) {
    float w[kMaxTerms];
    EvalBasis(GetParam(), light, w);
    double bound = kFloatSlack;
    for (int k = 0; k < terms; ++k)
      bound += kHalfLevel * FloatAt(file, floats_at + 4 * k) * std::abs(w[k]);
    for (size_t i = 0; i < m.Pixels(); ++i) {
      float a[3], b[3];
      EvalPixel(m, i, w, a);
      EvalPixel(back, i, w, b);
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(a[c], b[c], bound) << "pixel " << i;
    }
  }
  EXPECT_EQ(WriteToString(back), file);
}

INSTANTIATE_TEST_SUITE_P(Hsh, RtiRoundTrip,
                         ::testing::Values(Basis::kHsh4, Basis::kHsh9, Basis::kHsh16),
                         [](const auto& info) { return BasisName(info.param); });

TEST(RtiRoundTrip, ConstantTermRewritesIdentically) {
  Model m = RandomHshModel(4, 4, Basis::kHsh4, 12);
  for (size_t i = 0; i < m.coeffs.size(); i += 4) m.coeffs[i + 2] = 0.125f;
  const std::string file = WriteToString(m);
  EXPECT_EQ(ReadBytes(file).coeffs[2], 0.125f);
  EXPECT_EQ(WriteToString(ReadBytes(file)), file);
}

// ---- what the writer writes ------------------------------------------------------------------

TEST(RtiWriter, HeaderIsLikeRealFiles) {
  const std::string file = WriteToString(RandomHshModel(5, 3, Basis::kHsh9, 13));
  const std::string header = "#HSH1.2\r\n3\r\n5 3 3\r\n9 2 1\r\n";
  EXPECT_EQ(file.substr(0, header.size()), header);
  EXPECT_EQ(file.size(), header.size() + 8 * 9 + 5 * 3 * 3 * 9);
}

TEST(RtiWriter, RejectsModelsAnRtiCannotHold) {
  const auto expect = [](const Model& m, const std::string& needed) {
    try {
      WriteToString(m);
      ADD_FAILURE() << "accepted, expected: " << needed;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needed), std::string::npos) << e.what();
    }
  };
  Model ptm_basis = RandomHshModel(2, 2, Basis::kHsh9, 14);
  ptm_basis.basis = Basis::kPtm;
  ptm_basis.Allocate();
  expect(ptm_basis, "HSH basis");
  Model factored = RandomHshModel(2, 2, Basis::kHsh9, 14);
  factored.factoring = Factoring::kMalzbender;
  factored.Allocate();
  expect(factored, "rgb factoring with 3");
  Model linear = RandomHshModel(2, 2, Basis::kHsh9, 14);
  linear.linear_light = true;
  expect(linear, "linear light");
  Model nan = RandomHshModel(2, 2, Basis::kHsh9, 14);
  nan.coeffs[3] = std::nanf("");
  expect(nan, "non-finite");
}

TEST(RtiWriter, PathOverloadWritesAtomicallyAndDescribes) {
  const fs::path dir =
      fs::temp_directory_path() / ("rti_format_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Model m = RandomHshModel(6, 4, Basis::kHsh16, 15);
  WriteRti(dir / "m.rti", m);
  Model grey = m;
  grey.channels = 1;
  grey.Allocate();
  EXPECT_THROW(WriteRti(dir / "bad.rti", grey), InputError);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  EXPECT_EQ(ReadRti(dir / "m.rti").coeffs, ReadBytes(WriteToString(m)).coeffs);
  EXPECT_EQ(DescribeRti(dir / "m.rti"), "RTI HSH 6x4, 16 terms, 3 colours, 1 byte per term");
  EXPECT_THROW(DescribeRti(dir / "missing.rti"), InputError);
  fs::remove_all(dir);
}

// ---- hand-built files ------------------------------------------------------------------------

const std::vector<float> kScale = {2.0f, 1.0f, 0.5f, 4.0f};
const std::vector<float> kBias = {-1.0f, 0.0f, 0.25f, -2.0f};
int Byte(int pixel, int colour, int term) { return 10 + 50 * pixel + 20 * colour + 3 * term; }

// 2x2, 4 terms; `eol` is the line ending, comments before and between the data lines.
std::string Hsh4File(const std::string& eol, const std::string& dims = "2 2 3") {
  std::string f =
      "#HSH1.2" + eol + "# a comment" + eol + "3" + eol + "#" + eol + dims + eol + "4 2 1" + eol;
  f += Floats(kScale) + Floats(kBias);
  for (int p = 0; p < 4; ++p)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 4; ++k) f.push_back(static_cast<char>(Byte(p, c, k)));
  return f;
}

TEST(RtiReader, Hsh4KnownAnswerRowsTopFirst) {
  const Model m = ReadBytes(Hsh4File("\r\n"));
  ASSERT_EQ(m.basis, Basis::kHsh4);
  EXPECT_EQ(m.channels, 3);
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 2; ++col)
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 4; ++k) {  // value = byte / 255 * scale + bias; file pixel 0 top-left.
          const float want =
              static_cast<float>(Byte(row * 2 + col, c, k) / 255.0 * kScale[k] + kBias[k]);
          EXPECT_EQ(m.CoeffsAt(row, col)[c * 4 + k], want)
              << row << "," << col << " " << c << " " << k;
        }
  EXPECT_EQ(ReadBytes(Hsh4File("\n")).coeffs, m.coeffs) << "LF and CRLF headers read alike";
}

// ---- bad input -------------------------------------------------------------------------------

TEST(RtiReader, RejectsBadHeadersNamingTheFile) {
  const std::string data = Floats(kScale) + Floats(kBias) + std::string(2 * 2 * 12, '\x40');
  const auto file = [&](const std::string& type, const std::string& dims,
                        const std::string& basis) {
    return "#HSH1.2\r\n" + type + "\r\n" + dims + "\r\n" + basis + "\r\n" + data;
  };
  ExpectRejected("", "truncated");
  ExpectRejected("#HSH1.2\r\n", "truncated");
  ExpectRejected(std::string(5000, 'A'), "not a text line");
  ExpectRejected(file("1", "2 2 3", "4 2 1"), "RTI type 1");
  ExpectRejected(file("x", "2 2 3", "4 2 1"), "not an integer");
  ExpectRejected(file("3", "2 2 1", "4 2 1"), "colours");
  ExpectRejected(file("3", "2 2 3", "6 2 1"), "terms");
  ExpectRejected(file("3", "2 2 3", "4 2 2"), "bytes per element");
  ExpectRejected(file("3", "2 2", "4 2 1"), "expected 3 integers");
  ExpectRejected(file("3", "2 2 3 4", "4 2 1"), "expected 3 integers");
  ExpectRejected(file("3", "-2 2 3", "4 2 1"), "outside");
  ExpectRejected(file("3", "4000000000 4000000000 3", "4 2 1"), "outside");
  ExpectRejected(file("3", "2000000000 2000000000 3", "4 2 1"), "truncated");
  ExpectRejected(file("3", "3 2 3", "4 2 1"), "truncated");
  for (float bad : {std::nanf(""), INFINITY}) {
    std::string f = Hsh4File("\n");
    f.replace(f.find(Floats(kBias)) + 4, 4, Floats({bad}));
    ExpectRejected(f, "not finite");
  }
}

TEST(RtiReader, RejectsGarbageWithoutCrashing) {
  std::mt19937 rng(16);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bytes(trial * 7, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    if (trial % 2) bytes = "#HSH1.2\n3\n" + bytes;
    ExpectRejected(bytes);
  }
}

TEST(RtiReader, RejectsTruncatedFilesAtEveryCutPoint) {
  for (const std::string& file :
       {Hsh4File("\r\n"), WriteToString(RandomHshModel(3, 2, Basis::kHsh9, 17))}) {
    for (size_t cut = 0; cut < file.size(); ++cut) {
      for (size_t limit : {cut, file.size()}) {  // The limit, or the stream, ends early.
        std::istringstream in(file.substr(0, cut));
        try {
          ReadRti(in, "cut.rti", limit);
          ADD_FAILURE() << "cut at " << cut << " accepted";
        } catch (const InputError& e) {
          ASSERT_NE(std::string(e.what()).find("cut.rti"), std::string::npos) << e.what();
        }
      }
    }
  }
}

}  // namespace
}  // namespace ptm
