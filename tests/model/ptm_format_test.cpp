// .ptm reading and writing (model/ptm_format.h, formats.md): round trips of random models,
// hand-built files of every variant with known coefficients, and bad input of every kind.
#include "model/ptm_format.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "capture/base/error.h"
#include "tests/model/ptm_bound.h"

namespace ptm {
namespace {

namespace fs = std::filesystem;

// ---- helpers ---------------------------------------------------------------------------------

Model ReadBytes(const std::string& bytes, const std::string& name = "test.ptm") {
  std::istringstream in(bytes);
  return ReadPtm(in, name, bytes.size());
}

std::string WriteToString(const Model& m, PtmFormat format) {
  std::ostringstream out;
  WritePtm(out, m, format);
  return out.str();
}

// The message of the InputError `f` throws, or "accepted" when it throws none.
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

// Reading `bytes` throws InputError whose message names the source and contains `expect`.
void ExpectRejected(const std::string& bytes, const std::string& expect = "") {
  const std::string message = ErrorOf([&] { ReadBytes(bytes, "bad.ptm"); });
  EXPECT_EQ(message.rfind("bad.ptm: ", 0), 0u) << message << " for " << bytes.substr(0, 80);
  EXPECT_NE(message.find(expect), std::string::npos) << message << " lacks '" << expect << "'";
}

std::string Header(const std::string& format, int w, int h,
                   const std::string& scales = "1 1 1 1 1 1",
                   const std::string& biases = "0 0 0 0 0 0",
                   const std::string& version = "PTM_1.2") {
  return version + "\n" + format + "\n" + std::to_string(w) + "\n" + std::to_string(h) + "\n" +
         scales + "\n" + biases + "\n";
}

float Expected(int byte, int bias, double scale) {
  return static_cast<float>((byte - bias) * scale / 255.0);
}

Model RandomPtmModel(int w, int h, Factoring factoring, unsigned seed) {
  Model m;
  m.width = w, m.height = h, m.basis = Basis::kPtm, m.factoring = factoring, m.channels = 3;
  m.Allocate();
  std::mt19937 rng(seed);
  // Ranges like fitted PTMs (normalised): curvature terms mostly negative, a5 the mean level.
  const float lo[6] = {-0.6f, -0.6f, -0.3f, -0.5f, -0.5f, 0.0f};
  const float hi[6] = {0.1f, 0.1f, 0.3f, 0.5f, 0.5f, 1.0f};
  for (size_t i = 0; i < m.coeffs.size(); ++i) {
    const int k = static_cast<int>(i % 6);
    m.coeffs[i] = std::uniform_real_distribution<float>(lo[k], hi[k])(rng);
  }
  for (float& c : m.chroma) c = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
  return m;
}

// ---- round trips -----------------------------------------------------------------------------

// Bound on the render error of a written-and-read model (see ptm_writer.cpp, ChooseQuantiser):
// each coefficient moves by at most half a quantisation step (scale_k output units) by rounding,
// or, for the one pixel holding a plane's extreme value (it takes the end byte), by less than
// 1.004 steps (one step, plus what six-digit scales and the cover test's slack add); we allow
// 1.005. Chroma bytes are rounded: half a level. A render at light l then moves by at most
//   L: sum_k 1.005 scale_k |w_k(l)| / 255,   C = chroma * L: chroma' dL + dchroma |L|.
constexpr double kStepsPerCoefficient = 1.005;
// test::kChromaError and test::kFloatSlack (ptm_bound.h) cover the chroma bytes and float noise.

const std::vector<Eigen::Vector3d> kLights = {{0, 0, 1},
                                              {0.5, 0.3, 0.812404},
                                              {-0.7, 0.2, 0.684835},
                                              {0.1, -0.9, 0.424264},
                                              {0.99, 0, 0.141067}};

void ExpectRendersWithinBound(const Model& a, const Model& b, const std::vector<double>& scale) {
  test::ExpectRendersWithinBound(a, b, scale, kStepsPerCoefficient, kLights);
}

// RGB, and both factorings LRGB stores (C = chroma * L), which read back as malzbender.
TEST(PtmRoundTrip, RendersWithinQuantisationBoundAndRewritesIdentically) {
  for (unsigned seed = 1; seed < 13; ++seed) {
    const Factoring f = seed % 3 == 0   ? Factoring::kRgb
                        : seed % 3 == 1 ? Factoring::kMalzbender
                                        : Factoring::kLength;
    const PtmFormat format = f == Factoring::kRgb ? PtmFormat::kRgb : PtmFormat::kLrgb;
    const Model m = RandomPtmModel(16, 5, f, seed);
    const std::string file = WriteToString(m, format);
    const Model back = ReadBytes(file);
    EXPECT_EQ(back.factoring, f == Factoring::kRgb ? Factoring::kRgb : Factoring::kMalzbender);
    EXPECT_EQ(back.channels, 3);
    EXPECT_EQ(back.value_max, 255.0);
    ExpectRendersWithinBound(m, back, test::ScalesOf(file));
    EXPECT_EQ(WriteToString(back, format), file) << "seed " << seed;
  }
}

TEST(PtmRoundTrip, ConstantAndOneSignedPlanesRewriteIdentically) {
  Model m = RandomPtmModel(8, 3, Factoring::kMalzbender, 4);
  for (size_t i = 0; i < m.Pixels(); ++i) {
    float* a = m.coeffs.data() + i * 6;
    a[0] = 0, a[1] = -0.25f - 0.01f * (i % 5), a[2] = 0.5f, a[5] = 0.2f + 0.03f * (i % 7);
  }
  const std::string file = WriteToString(m, PtmFormat::kLrgb);
  const Model back = ReadBytes(file);
  ExpectRendersWithinBound(m, back, test::ScalesOf(file));
  EXPECT_EQ(WriteToString(back, PtmFormat::kLrgb), file);
}

// ---- what the writer writes ------------------------------------------------------------------

// "d.d d.d ..." (decimals) or "d d ...": six fields, single spaces, nothing else.
bool SixNumbers(const std::string& line, bool decimals) {
  std::string pattern;
  for (char c : line) pattern += std::isdigit(static_cast<unsigned char>(c)) ? 'd' : c;
  std::string one = decimals ? "d.d" : "d", want;
  for (int i = 0; i < 6; ++i) want += (i ? " " : "") + one;
  std::string squeezed;  // Runs of digits to one 'd'.
  for (char c : pattern)
    if (!(c == 'd' && !squeezed.empty() && squeezed.back() == 'd')) squeezed += c;
  return squeezed == want;
}

// LF only, width and height on their own lines, six floats, six integer biases, no trailing
// spaces; then 6 + 3 bytes per pixel (LRGB) or three blocks of 6 (RGB).
TEST(PtmWriter, HeaderIsWhatRtiViewerNeeds) {
  for (PtmFormat format : {PtmFormat::kLrgb, PtmFormat::kRgb}) {
    const bool lrgb = format == PtmFormat::kLrgb;
    const Model m = RandomPtmModel(8, 3, lrgb ? Factoring::kMalzbender : Factoring::kRgb, 5);
    const std::string file = WriteToString(m, format);
    std::istringstream in(file);
    std::vector<std::string> lines(6);
    for (std::string& line : lines) std::getline(in, line);
    EXPECT_EQ(lines[0] + lines[1] + lines[2] + lines[3],
              std::string("PTM_1.2") + (lrgb ? "PTM_FORMAT_LRGB" : "PTM_FORMAT_RGB") + "83");
    EXPECT_TRUE(SixNumbers(lines[4], true)) << lines[4];
    EXPECT_TRUE(SixNumbers(lines[5], false)) << lines[5];
    EXPECT_EQ(file.size() - static_cast<size_t>(in.tellg()), 8u * 3 * (lrgb ? 9 : 18));
  }
}

TEST(PtmWriter, StoresRowsBottomToTop) {
  Model m = RandomPtmModel(4, 3, Factoring::kMalzbender, 6);
  std::fill(m.chroma.begin(), m.chroma.end(), 0.0f);
  for (int col = 0; col < 4; ++col) m.chroma[col * 3] = 1.0f;  // Red in the top row only.
  const std::string file = WriteToString(m, PtmFormat::kLrgb);
  const std::string rgb = file.substr(file.size() - 4 * 3 * 3);
  for (int col = 0; col < 4; ++col) {
    EXPECT_EQ(static_cast<uint8_t>(rgb[col * 3]), 0) << "the first row written is the bottom row";
    EXPECT_EQ(static_cast<uint8_t>(rgb[(8 + col) * 3]), 255)
        << "the last row written is the top row";
  }
}

TEST(PtmWriter, RejectsModelsAPtmCannotHoldSayingWhatIsNeeded) {
  struct Case {
    Factoring factoring;
    PtmFormat format;
    std::function<void(Model&)> change;
    const char* needed;
  };
  const std::vector<Case> cases = {
      {Factoring::kRgb, PtmFormat::kRgb, [](Model& m) { m.basis = Basis::kHsh9; }, "PTM basis"},
      {Factoring::kPlane, PtmFormat::kLrgb, [](Model&) {}, "malzbender or length"},
      {Factoring::kRgb, PtmFormat::kLrgb, [](Model&) {}, "malzbender or length"},
      {Factoring::kMalzbender, PtmFormat::kRgb, [](Model&) {}, "rgb factoring with 3"},
      {Factoring::kRgb, PtmFormat::kRgb, [](Model& m) { m.channels = 1; }, "rgb factoring with 3"},
      {Factoring::kRgb, PtmFormat::kRgb, [](Model& m) { m.linear_light = true; }, "linear light"},
      {Factoring::kRgb, PtmFormat::kRgb, [](Model& m) { m.coeffs[5] = NAN; }, "non-finite"},
  };
  for (const Case& c : cases) {
    Model m = RandomPtmModel(4, 2, c.factoring, 7);
    c.change(m);
    if (m.coeffs.size() != m.Pixels() * m.FloatsPerPixel()) m.Allocate();
    const std::string message = ErrorOf([&] { WriteToString(m, c.format); });
    EXPECT_NE(message.find(c.needed), std::string::npos) << message;
  }
}

TEST(PtmWriter, PathOverloadWritesAtomicallyAndReadsBack) {
  const fs::path dir =
      fs::temp_directory_path() / ("ptm_format_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Model m = RandomPtmModel(8, 4, Factoring::kMalzbender, 8);
  WritePtm(dir / "m.ptm", m, PtmFormat::kLrgb);
  EXPECT_THROW(WritePtm(dir / "bad.ptm", m, PtmFormat::kRgb), InputError);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1)
      << "only m.ptm: no temporary file left, no bad.ptm";
  EXPECT_EQ(ReadPtm(dir / "m.ptm").coeffs, ReadBytes(WriteToString(m, PtmFormat::kLrgb)).coeffs);
  EXPECT_EQ(DescribePtm(dir / "m.ptm"), "PTM_1.2 PTM_FORMAT_LRGB 8x4");
  std::ofstream(dir / "lut.ptm", std::ios::binary) << Header("PTM_FORMAT_PTM_LUT", 2, 2);
  EXPECT_NE(ErrorOf([&] { DescribePtm(dir / "lut.ptm"); }).find("not supported"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadPtm(dir / "missing.ptm"); }).find("missing.ptm"), std::string::npos);
  fs::remove_all(dir);
}

// ---- hand-built files, known coefficients ---------------------------------------------------

// 2x2 files: file pixel fi counts from the bottom-left; model row = 1 - file row.
int FilePixel(int row, int col) { return (1 - row) * 2 + col; }
const double kScale[6] = {0.5, 1, 2, 1.5, 1, 4};
const int kBias[6] = {0, 10, 128, 3, 0, 7};
const char* kScaleLine = "0.5 1 2 1.5 1 4";
const char* kBiasLine = "0 10 128 3 0 7";
int CoeffByte(int c, int fi, int k) { return 1 + 80 * c + 12 * fi + 2 * k; }  // <= 207.
int ColourByte(int fi, int c) { return 30 + 50 * fi + 7 * c; }

void ExpectKnownAnswer(const Model& m, int planes, bool colours) {
  for (int row = 0; row < 2; ++row) {
    for (int col = 0; col < 2; ++col) {
      const int fi = FilePixel(row, col);
      for (int p = 0; p < planes * 6; ++p)
        EXPECT_EQ(m.CoeffsAt(row, col)[p],
                  Expected(CoeffByte(p / 6, fi, p % 6), kBias[p % 6], kScale[p % 6]))
            << row << "," << col << " plane " << p / 6 << " term " << p % 6;
      for (int c = 0; c < (colours ? 3 : 0); ++c)
        EXPECT_EQ(m.chroma[(row * 2 + col) * 3 + c], static_cast<float>(ColourByte(fi, c) / 255.0));
    }
  }
}

// A 2x2 file: RGB is three blocks of six bytes per pixel, LUM one, LRGB six then three (1.2)
// or nine interleaved per pixel (1.1); `head` replaces the header.
std::string Small(const std::string& format, const std::string& version = "PTM_1.2",
                  std::string head = "") {
  std::string f = head.empty() ? Header(format, 2, 2, kScaleLine, kBiasLine, version) : head;
  const auto put = [&f](int byte) { f.push_back(static_cast<char>(byte)); };
  const bool lrgb = format == "PTM_FORMAT_LRGB", interleaved = version == "PTM_1.1";
  for (int c = 0; c < (format == "PTM_FORMAT_RGB" ? 3 : 1); ++c) {
    for (int fi = 0; fi < 4; ++fi) {
      for (int k = 0; k < 6; ++k) put(CoeffByte(c, fi, k));
      for (int j = 0; j < (lrgb && interleaved ? 3 : 0); ++j) put(ColourByte(fi, j));
    }
  }
  for (int fi = 0; fi < (lrgb && !interleaved ? 4 : 0); ++fi)
    for (int j = 0; j < 3; ++j) put(ColourByte(fi, j));
  return f;
}

TEST(PtmReader, Rgb12KnownAnswer) {
  const Model m = ReadBytes(Small("PTM_FORMAT_RGB"));
  EXPECT_EQ(m.basis, Basis::kPtm);
  EXPECT_EQ(m.factoring, Factoring::kRgb);
  EXPECT_EQ(m.channels, 3);
  EXPECT_TRUE(m.chroma.empty());
  ExpectKnownAnswer(m, 3, false);
}

TEST(PtmReader, LrgbKnownAnswerSeparateBlocks12AndInterleaved11) {
  for (const char* version : {"PTM_1.2", "PTM_1.1"}) {
    const Model m = ReadBytes(Small("PTM_FORMAT_LRGB", version));
    EXPECT_EQ(m.factoring, Factoring::kMalzbender);
    ExpectKnownAnswer(m, 1, true);
  }
}

TEST(PtmReader, LumKnownAnswer) {
  const Model m = ReadBytes(Small("PTM_FORMAT_LUM"));
  EXPECT_EQ(m.channels, 1);
  EXPECT_EQ(m.factoring, Factoring::kRgb);
  ExpectKnownAnswer(m, 1, false);
}

TEST(PtmReader, HeaderToleratesCrlfAndSizeOnOneLine) {
  const Model lf = ReadBytes(Small("PTM_FORMAT_LRGB"));
  const std::string crlf = std::string("PTM_1.2\r\nPTM_FORMAT_LRGB\r\n2 2\r\n") + kScaleLine +
                           "\r\n" + kBiasLine + "\r\n";
  const Model m = ReadBytes(Small("PTM_FORMAT_LRGB", "PTM_1.2", crlf));
  EXPECT_EQ(m.coeffs, lf.coeffs);
  EXPECT_EQ(m.chroma, lf.chroma);
}

// ---- bad input -------------------------------------------------------------------------------

TEST(PtmReader, RejectsBadHeadersNamingTheFile) {
  const std::string body(2 * 2 * 9, '\x40');
  ExpectRejected("", "truncated");
  ExpectRejected("PTM_1.2", "truncated");
  ExpectRejected("PTM_1.3\n" + Header("PTM_FORMAT_LRGB", 2, 2).substr(8) + body, "not a PTM");
  ExpectRejected(std::string(5000, 'A'), "not a text line");
  ExpectRejected(Header("PTM_FORMAT_XYZ", 2, 2) + body, "unknown PTM format");
  for (const char* name : {"PTM_FORMAT_PTM_LUT", "PTM_FORMAT_PTM_C_LUT", "PTM_FORMAT_JPEGLS_RGB",
                           "PTM_FORMAT_JPEGLS_LRGB"})
    ExpectRejected(Header(name, 2, 2) + body, std::string(name) + " is not supported");
  ExpectRejected("PTM_1.2\nPTM_FORMAT_LRGB\n2 2 2\n1 1 1 1 1 1\n0 0 0 0 0 0\n" + body,
                 "width and height");
  ExpectRejected(Header("PTM_FORMAT_LRGB", -2, 2) + body, "not a positive integer");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 0, 2) + body, "not a positive integer");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 2, 2, "1 1 1 1 1") + body, "expected 6 scales");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 2, 2, "1 1 1 1 1 x") + body, "not a number");
  for (const char* s : {"nan", "inf", "-inf", "1e400", "2e6"})
    ExpectRejected(Header("PTM_FORMAT_LRGB", 2, 2, std::string("1 1 ") + s + " 1 1 1") + body,
                   "scale");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 2, 2, "1 1 1 1 1 1", "0 0 1.5 0 0 0") + body,
                 "not an integer");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 2, 2, "1 1 1 1 1 1", "0 0 0 0 0") + body,
                 "expected 6 integers");
}

TEST(PtmReader, RejectsHugeDimensionsBeforeAllocating) {
  ExpectRejected("PTM_1.2\nPTM_FORMAT_RGB\n4000000000\n4000000000\n1 1 1 1 1 1\n0 0 0 0 0 0\n",
                 "not a positive integer");
  ExpectRejected(Header("PTM_FORMAT_RGB", 2000000000, 2000000000) + std::string(100, 'x'),
                 "truncated");
  ExpectRejected(Header("PTM_FORMAT_LRGB", 3, 2) + std::string(3 * 2 * 9 - 1, 'x'), "truncated");
}

TEST(PtmReader, RejectsGarbageWithoutCrashing) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bytes(trial * 7, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    if (trial % 2) bytes = "PTM_1.2\n" + bytes;
    ExpectRejected(bytes);
  }
}

// Every proper prefix of a valid file, and every prefix with a size limit beyond what the stream
// holds, is rejected with an InputError naming the file.
void ExpectEveryCutRejected(const std::string& file) {
  ASSERT_NO_THROW(ReadBytes(file));
  for (size_t cut = 0; cut < file.size(); ++cut) {
    for (size_t limit : {cut, file.size()}) {
      std::istringstream in(file.substr(0, cut));
      const std::string message = ErrorOf([&] { ReadPtm(in, "cut.ptm", limit); });
      ASSERT_EQ(message.rfind("cut.ptm: ", 0), 0u) << "cut at " << cut << ": " << message;
    }
  }
}

// ---- JPEG variants ---------------------------------------------------------------------------

// A w x h greyscale JPEG whose first h/2 rows (the image's bottom half: JPEG rows are stored
// bottom first) are `bottom` and the rest `top`. Uniform 8x8 blocks at quality 100 decode exactly.
std::vector<uint8_t> JpegPlane(int w, int h, int bottom, int top) {
  cv::Mat image(h, w, CV_8U, cv::Scalar(top));
  image.rowRange(0, h / 2).setTo(bottom);
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 100});
  const cv::Mat back = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(cv::countNonZero(back != image), 0) << "precondition: the plane decodes exactly";
  return jpeg;
}

struct PlaneSpec {
  int bottom = 128, top = 128, transform = 0, order = 0, reference = -1;
  std::vector<uint8_t> side;  // 5-byte records.
  std::vector<uint8_t> jpeg;  // Empty: JpegPlane(bottom, top).
};

std::vector<uint8_t> Side(uint32_t index, uint8_t value) {
  return {uint8_t(index >> 24), uint8_t(index >> 16), uint8_t(index >> 8), uint8_t(index), value};
}

std::string JpegPtm(const std::string& format, int w, int h, std::vector<PlaneSpec> planes) {
  std::string f = Header(format, w, h) + "100\n";
  for (PlaneSpec& p : planes)
    if (p.jpeg.empty()) p.jpeg = JpegPlane(w, h, p.bottom, p.top);
  const auto line = [&](auto field) {
    for (size_t i = 0; i < planes.size(); ++i)
      f += std::to_string(field(planes[i])) + (i + 1 < planes.size() ? " " : "\n");
  };
  line([](const PlaneSpec& p) { return p.transform; });
  line([](const PlaneSpec&) { return 0; });
  line([](const PlaneSpec&) { return 0; });
  line([](const PlaneSpec& p) { return p.order; });
  line([](const PlaneSpec& p) { return p.reference; });
  line([](const PlaneSpec& p) { return p.jpeg.size(); });
  line([](const PlaneSpec& p) { return p.side.size(); });
  for (const PlaneSpec& p : planes)
    f += std::string(p.jpeg.begin(), p.jpeg.end()) + std::string(p.side.begin(), p.side.end());
  return f;
}

// 8x16 JPEG_LRGB with every rule of formats.md: references reconstructed in the order line's
// order (3, 0, 1, 2, 7, 6, 4, 5, 8), inversion, wrap of negatives by +256, results over 255 kept,
// side information (index rows counted from the top) that later planes build on.
std::vector<PlaneSpec> LrgbPlanes() {
  std::vector<PlaneSpec> p(9);
  const int order[9] = {1, 2, 3, 0, 6, 7, 5, 4, 8};
  for (int i = 0; i < 9; ++i) p[i].order = order[i];
  p[3].bottom = 100, p[3].top = 40, p[3].side = Side(1, 200);  // Model pixel (0, 1).
  p[0].bottom = 130, p[0].top = 60, p[0].reference = 3, p[0].transform = 1;
  p[1].bottom = 20, p[1].top = 200, p[1].reference = 0;
  p[2].bottom = 128, p[2].top = 250, p[2].reference = 1;
  p[7].bottom = 128, p[7].top = 100, p[7].reference = 2, p[7].transform = 1;
  p[6].bottom = 10, p[6].top = 60, p[6].reference = 3;
  p[4].bottom = 77, p[4].top = 88, p[4].side = Side(0, 9);  // Model pixel (0, 0) ...
  const std::vector<uint8_t> last = Side(15 * 8 + 7, 250);  // ... and (15, 7).
  p[4].side.insert(p[4].side.end(), last.begin(), last.end());
  p[8].bottom = 200, p[8].top = 10;
  return p;
}

TEST(PtmReader, JpegLrgbKnownAnswer) {
  const Model m = ReadBytes(JpegPtm("PTM_FORMAT_JPEG_LRGB", 8, 16, LrgbPlanes()));
  ASSERT_EQ(m.factoring, Factoring::kMalzbender);
  // Reconstructed bytes per plane: image bottom half, top half, pixel (0, 1) (side info on 3).
  const int expect[9][3] = {
      {157, 147, 243},  // 255 - p3 + d - 128: 255-100+130-128, 255-40+60-128, 255-200+60-128+256
      {49, 219, 315},   // p0 + d - 128; 315 > 255 is kept
      {49, 341, 437},   // p1 + d - 128
      {100, 40, 200},   // decoded; side info at (0, 1)
      {77, 88, 88},     // decoded; side info at (0, 0) and (15, 7), checked below
      {128, 128, 128},  // decoded
      {238, 228, 132},  // p3 + d - 128: -18 + 256, -28 + 256, 200+60-128
      {206, 142, 46},   // 255 - p2 + d - 128: 255-49, 255-341+100-128+256, 255-437-28+256
      {200, 10, 10},    // decoded
  };
  for (int row = 0; row < 16; ++row) {
    for (int col = 0; col < 8; ++col) {
      const int part = row == 0 && col == 1 ? 2 : row < 8 ? 1 : 0;
      for (int p = 0; p < 9; ++p) {
        int byte = expect[p][part];
        if (p == 4 && row == 0 && col == 0) byte = 9;
        if (p == 4 && row == 15 && col == 7) byte = 250;
        const float value = static_cast<float>(byte / 255.0);  // Scale 1, bias 0.
        const float got = p < 6 ? m.CoeffsAt(row, col)[p] : m.chroma[(row * 8 + col) * 3 + p - 6];
        EXPECT_EQ(got, value) << "plane " << p << " at " << row << "," << col;
      }
    }
  }
}

TEST(PtmReader, JpegRgbKnownAnswer) {
  std::vector<PlaneSpec> planes(18);
  for (int p = 0; p < 18; ++p) planes[p].bottom = planes[p].top = 5 + 13 * p, planes[p].order = p;
  const Model m = ReadBytes(JpegPtm("PTM_FORMAT_JPEG_RGB", 8, 8, planes));
  ASSERT_EQ(m.factoring, Factoring::kRgb);
  for (int row = 0; row < 8; ++row)
    for (int col = 0; col < 8; ++col)
      for (int p = 0; p < 18; ++p)  // Plane c * 6 + k is coefficient k of channel c.
        EXPECT_EQ(m.CoeffsAt(row, col)[p], static_cast<float>((5 + 13 * p) / 255.0));
}

TEST(PtmReader, RejectsBadJpegPlaneTables) {
  const auto with = [](const std::function<void(std::vector<PlaneSpec>&)>& change) {
    std::vector<PlaneSpec> p = LrgbPlanes();
    change(p);
    return JpegPtm("PTM_FORMAT_JPEG_LRGB", 8, 16, p);
  };
  ExpectRejected(with([](auto& p) { p[5].transform = 2; }), "motion compensation");
  ExpectRejected(with([](auto& p) { p[5].transform = 3; }), "unknown transform");
  ExpectRejected(with([](auto& p) { p[5].order = 0; }), "permutation");
  ExpectRejected(with([](auto& p) { p[5].reference = 5; }), "refers to itself");
  ExpectRejected(with([](auto& p) { p[3].reference = 0; }), "after it");
  ExpectRejected(with([](auto& p) { p[5].side = {1, 2, 3}; }), "multiple of 5");
  ExpectRejected(with([](auto& p) { p[5].side = Side(128, 1); }), "side information");
  ExpectRejected(with([](auto& p) { p[5].jpeg = JpegPlane(8, 8, 1, 1); }), "the header says");
  ExpectRejected(with([](auto& p) { p[5].jpeg.assign(600, 'x'); }), "not a JPEG");
  // A frame header and no scan: the size is right but there is nothing to decode.
  ExpectRejected(with([](auto& p) {
                   p[5].jpeg = {0xFF, 0xD8, 0xFF, 0xC0, 0,    11, 8,    0,   16,
                                0,    8,    1,    1,    0x11, 0,  0xFF, 0xD9};
                   p[5].jpeg.resize(600, 0);
                 }),
                 "cannot be decoded");
  std::string f = with([](auto&) {});
  ExpectRejected(f.replace(f.find("\n100\n"), 5, "\n101\n"), "quality");
  f = with([](auto&) {});
  ExpectRejected(f.replace(f.find("\n0 0 0 0 0 0 0 0 0\n"), 19, "\n0 0 0 0 0 0 0 0\n"),
                 "expected 9");
  // Sizes the compressed data cannot hold, and sizes beyond any JPEG plane.
  const auto resized = [&](const std::string& size) {
    std::string file = with([](auto&) {});
    return file.replace(file.find("\n8\n16\n"), 6, size);
  };
  ExpectRejected(resized("\n20000\n20000\n"), "cannot hold");
  ExpectRejected(resized("\n2000000000\n2000000000\n"), "beyond");
  ExpectRejected(resized("\n4000000000\n4000000000\n"), "not a positive integer");
}

TEST(PtmReader, RejectsTruncatedFilesAtEveryCutPoint) {
  ExpectEveryCutRejected(Small("PTM_FORMAT_RGB"));
  ExpectEveryCutRejected(Small("PTM_FORMAT_LRGB"));
  ExpectEveryCutRejected(Small("PTM_FORMAT_LRGB", "PTM_1.1"));
  ExpectEveryCutRejected(Small("PTM_FORMAT_LUM"));
  ExpectEveryCutRejected(
      WriteToString(RandomPtmModel(4, 3, Factoring::kMalzbender, 10), PtmFormat::kLrgb));
  ExpectEveryCutRejected(JpegPtm("PTM_FORMAT_JPEG_LRGB", 8, 16, LrgbPlanes()));
}

}  // namespace
}  // namespace ptm
