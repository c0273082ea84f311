// ReadEncodingTag (capture/codecs/encoding_tags.h): each kind of tag read back from files our
// writers make and from metadata built byte by byte (tag_builders.h), PNG's and JPEG's
// precedence, and damaged metadata handled as the header documents: InputError naming the
// file where the container breaks, "says nothing" (damaged) where a tag block does.
#include "capture/codecs/encoding_tags.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/exif.h"
#include "capture/codecs/icc_profile.h"
#include "capture/codecs/image_io.h"
#include "tests/capture/codecs/tag_builders.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using test::Bytes;

cv::Mat Pattern(int type, int rows = 24, int cols = 32) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : CV_MAT_DEPTH(type) == CV_32F ? 1 : 255);
  return m;
}

ImageWriteOptions Tag(const Encoding& e) {
  ImageWriteOptions o;
  o.encoding_tag = e;
  return o;
}

// The tag says `expected`, its source is "file tags: " + its evidence, and that evidence
// contains `evidence`.
// Gammas stored in the file compare exactly; `gamma_tolerance` is for fitted ones.
void ExpectTag(const EncodingTag& tag, const Encoding& expected, const std::string& evidence,
               double gamma_tolerance = 1e-9) {
  ASSERT_TRUE(tag.encoding) << tag.evidence;
  EXPECT_EQ(tag.encoding->transfer, expected.transfer) << tag.evidence;
  if (expected.transfer == Transfer::kGamma) {
    EXPECT_NEAR(tag.encoding->gamma, expected.gamma, gamma_tolerance) << tag.evidence;
  }
  EXPECT_EQ(tag.encoding->source, "file tags: " + tag.evidence);
  EXPECT_NE(tag.evidence.find(evidence), std::string::npos) << tag.evidence;
}
void ExpectNothing(const EncodingTag& tag, const std::string& evidence, bool damaged) {
  EXPECT_FALSE(tag.encoding) << tag.evidence;
  EXPECT_EQ(tag.damaged, damaged) << tag.evidence;
  if (evidence.empty()) {
    EXPECT_EQ(tag.evidence, "");
  } else {
    EXPECT_NE(tag.evidence.find(evidence), std::string::npos) << tag.evidence;
  }
}

class EncodingTags : public ::testing::Test {
 protected:
  fs::path Write(const std::string& name, const Bytes& bytes) {
    test::WriteBytes(dir_ / name, bytes);
    return dir_ / name;
  }
  Bytes PlainPng() {
    WriteImageAtomic(dir_ / "plain.png", Pattern(CV_8UC3));
    return test::ReadBytes(dir_ / "plain.png");
  }
  Bytes PlainJpeg() {
    WriteImageAtomic(dir_ / "plain.jpg", Pattern(CV_8UC3));
    return test::ReadBytes(dir_ / "plain.jpg");
  }
  EncodingTag PngWith(const std::vector<Bytes>& chunks) {
    return ReadEncodingTag(Write("t.png", test::WithPngChunks(PlainPng(), chunks)));
  }
  EncodingTag JpegWith(const std::vector<Bytes>& segments) {
    return ReadEncodingTag(Write("t.jpg", test::WithJpegSegments(PlainJpeg(), segments)));
  }
  EncodingTag Icc(const Bytes& profile) {
    return EncodingFromIccProfile(profile.data(), profile.size());
  }
  test::TempDir dir_;
};

// ---- Our writers' tags, read back ----------------------------------------------------------

TEST_F(EncodingTags, PngWriterTagsReadBackAsWritten) {
  WriteImageAtomic(dir_ / "srgb.png", Pattern(CV_8UC3), Tag(Encoding::Srgb()));
  ExpectTag(ReadEncodingTag(dir_ / "srgb.png"), Encoding::Srgb(), "PNG sRGB chunk");
  WriteImageAtomic(dir_ / "linear.png", Pattern(CV_16UC3), Tag(Encoding::Linear()));
  ExpectTag(ReadEncodingTag(dir_ / "linear.png"), Encoding::Linear(), "PNG gAMA 100000");
  // gAMA stores 100000 / 2.2 rounded (45455); the gamma read back is 2.2, not 2.19998.
  WriteImageAtomic(dir_ / "g22.png", Pattern(CV_8UC1), Tag(Encoding::Gamma(2.2)));
  ExpectTag(ReadEncodingTag(dir_ / "g22.png"), Encoding::Gamma(2.2), "PNG gAMA 45455: gamma 2.2");
  WriteImageAtomic(dir_ / "g18.png", Pattern(CV_8UC3), Tag(Encoding::Gamma(1.8)));
  ExpectTag(ReadEncodingTag(dir_ / "g18.png"), Encoding::Gamma(1.8), "gamma 1.8");
  // The pixels are untouched by the tags (OpenCV decodes them exactly).
  const cv::Mat back = cv::imread((dir_ / "linear.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back.type(), CV_16UC3);
}

TEST_F(EncodingTags, UntaggedWritesAreTheBytesOfBeforeAndSayNothing) {
  const cv::Mat image = Pattern(CV_16UC3);
  WriteImageAtomic(dir_ / "a.png", image);
  WriteImageAtomic(dir_ / "b.png", image, ImageWriteOptions{});
  EXPECT_EQ(test::ReadBytes(dir_ / "a.png"), test::ReadBytes(dir_ / "b.png"));
  ExpectNothing(ReadEncodingTag(dir_ / "a.png"), "", false);  // A 16-bit PNG with no tags.
  const cv::Mat photo = Pattern(CV_8UC3);
  WriteImageAtomic(dir_ / "a.jpg", photo, 90);
  ImageWriteOptions q90;
  q90.jpeg_quality = 90;
  WriteImageAtomic(dir_ / "b.jpg", photo, q90);
  const Bytes jpeg = test::ReadBytes(dir_ / "a.jpg");
  EXPECT_EQ(jpeg, test::ReadBytes(dir_ / "b.jpg"));
  ASSERT_GT(jpeg.size(), 10u);
  EXPECT_EQ(std::string(jpeg.begin() + 6, jpeg.begin() + 10), "JFIF");  // JFIF alone says nothing:
  ExpectNothing(ReadEncodingTag(dir_ / "a.jpg"), "", false);
}

TEST_F(EncodingTags, JpegWriterExifSaysSrgbAndDecodesAsBefore) {
  const cv::Mat image = Pattern(CV_8UC3, 40, 56);
  WriteImageAtomic(dir_ / "plain.jpg", image, 92);
  ImageWriteOptions o = Tag(Encoding::Srgb());
  o.jpeg_quality = 92;
  WriteImageAtomic(dir_ / "srgb.jpg", image, o);
  ExpectTag(ReadEncodingTag(dir_ / "srgb.jpg"), Encoding::Srgb(), "EXIF ColorSpace 1 (sRGB)");
  // The Exif segment changes no pixel, through OpenCV's decoder and ours.
  const cv::Mat ours = ReadImage(dir_ / "srgb.jpg");
  EXPECT_EQ(cv::norm(ours, ReadImage(dir_ / "plain.jpg"), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(cv::imread((dir_ / "srgb.jpg").string()), ours, cv::NORM_INF), 0.0);
}

TEST_F(EncodingTags, WritersRefuseTagsTheFormatCannotHoldAndLeaveNoFile) {
  EXPECT_THROW(WriteImageAtomic(dir_ / "a.jpg", Pattern(CV_8UC3), Tag(Encoding::Linear())),
               InputError);
  EXPECT_THROW(WriteImageAtomic(dir_ / "b.jpg", Pattern(CV_8UC3), Tag(Encoding::Gamma(2.2))),
               InputError);
  EXPECT_THROW(WriteImageAtomic(dir_ / "c.exr", Pattern(CV_32FC3), Tag(Encoding::Srgb())),
               InputError);
  EXPECT_THROW(WriteImageAtomic(dir_ / "d.png", Pattern(CV_8UC3), Tag(Encoding::Gamma(9))),
               InputError);
  EXPECT_TRUE(fs::is_empty(dir_.path()));
  WriteImageAtomic(dir_ / "e.exr", Pattern(CV_32FC3), Tag(Encoding::Linear()));
  ExpectTag(ReadEncodingTag(dir_ / "e.exr"), Encoding::Linear(), "OpenEXR: linear");
}

// ---- Exif, built byte by byte --------------------------------------------------------------

TEST_F(EncodingTags, ExifColorSpaceInBothByteOrders) {
  for (bool big : {true, false}) {
    SCOPED_TRACE(big ? "big-endian" : "little-endian");
    ExpectTag(JpegWith({test::ExifSegment(test::ExifBlock(big, 1))}), Encoding::Srgb(),
              "EXIF ColorSpace 1 (sRGB)");
    // Uncalibrated with DCF's Adobe RGB index: Adobe RGB's gamma, 563/256.
    ExpectTag(JpegWith({test::ExifSegment(test::ExifBlock(big, 0xFFFF, "R03"))}),
              Encoding::Gamma(563.0 / 256), "interoperability index 'R03' (Adobe RGB)");
    ExpectNothing(JpegWith({test::ExifSegment(test::ExifBlock(big, 0xFFFF, "R98"))}),
                  "uncalibrated", false);
    ExpectNothing(JpegWith({test::ExifSegment(test::ExifBlock(big, 0xFFFF))}),
                  "no interoperability index", false);
    ExpectTag(JpegWith({test::ExifSegment(test::ExifBlock(big, 2))}), Encoding::Gamma(563.0 / 256),
              "Adobe RGB");
    ExpectNothing(JpegWith({test::ExifSegment(test::ExifBlock(big, 7))}), "ColorSpace 0x0007",
                  false);
  }
}

TEST_F(EncodingTags, TruncatedOrLyingExifSaysNothingAndIsMarkedDamaged) {
  Bytes exif = test::ExifBlock(false, 1);
  const EncodingTag cut = EncodingFromExif(exif.data(), 20);  // Cut inside IFD0.
  ExpectNothing(cut, "EXIF damaged", true);
  // The same cut inside a sound JPEG: the file still reads, its tags say nothing.
  ExpectNothing(JpegWith({test::ExifSegment(Bytes(exif.begin(), exif.begin() + 30))}),
                "EXIF damaged", true);
  exif[4] = 0xF0;  // IFD0's offset far outside the block.
  ExpectNothing(EncodingFromExif(exif.data(), exif.size()), "EXIF damaged", true);
  ExpectNothing(EncodingFromExif(exif.data(), 0), "EXIF damaged", true);
}

// ---- ICC profiles, built byte by byte ------------------------------------------------------

TEST_F(EncodingTags, IccCurvOfEachKind) {
  ExpectTag(Icc(test::RgbProfile(test::IccCurv({}))), Encoding::Linear(),
            "curv of no entries = linear");
  ExpectTag(Icc(test::RgbProfile(test::IccGamma(2.2), "Adobe RGB (1998)")),
            Encoding::Gamma(563.0 / 256),
            "ICC profile 'Adobe RGB (1998)': r, g, b TRC gamma 2.199 (curv)");
  ExpectTag(Icc(test::RgbProfile(test::IccGamma(1.0))), Encoding::Linear(), "linear");
  ExpectTag(Icc(test::RgbProfile(test::IccTable(1024, test::SrgbDecode), "sRGB IEC61966-2.1")),
            Encoding::Srgb(),
            "ICC profile 'sRGB IEC61966-2.1': r, g, b TRC table of 1024 entries = sRGB");
  ExpectTag(Icc(test::RgbProfile(test::IccTable(256, [](double v) { return v; }))),
            Encoding::Linear(), "= linear");
  // A gamma table is fitted; 16-bit entries leave its gamma within one step (0.001) of the
  // rounding the fit reports.
  const EncodingTag g18 =
      Icc(test::RgbProfile(test::IccTable(256, [](double v) { return std::pow(v, 1.8); })));
  ExpectTag(g18, Encoding::Gamma(1.8), "~ gamma 1.8", 0.0011);
  // A steep gamma whose first entries round to 0 (its 16-bit table cannot resolve black).
  const EncodingTag g24 =
      Icc(test::RgbProfile(test::IccTable(4096, [](double v) { return std::pow(v, 2.4); })));
  ExpectTag(g24, Encoding::Gamma(2.4), "~ gamma 2.4", 0.0011);
  // A pure gamma 2.2 table is not sRGB: they differ by 3% of full scale near black.
  const EncodingTag g22 =
      Icc(test::RgbProfile(test::IccTable(1024, [](double v) { return std::pow(v, 2.2); })));
  ExpectTag(g22, Encoding::Gamma(2.2), "~ gamma 2.2", 0.0011);
  // A table longer than 16-bit code values need is not judged (a hostile one would cost time).
  ExpectNothing(Icc(test::RgbProfile(test::IccCurv(std::vector<uint16_t>(70000, 7)))),
                "table of 70000 entries is not judged", false);
  // An S-curve is neither: it says nothing, and why.
  const EncodingTag s =
      Icc(test::RgbProfile(test::IccTable(64, [](double v) { return v * v * (3 - 2 * v); })));
  ExpectNothing(s, "fits neither sRGB", false);
}

TEST_F(EncodingTags, IccParametricCurvesOfEachType) {
  ExpectTag(Icc(test::RgbProfile(test::IccPara(0, {2.2}))), Encoding::Gamma(2.2),
            "parametric gamma 2.2 (type 0)");
  ExpectTag(Icc(test::RgbProfile(test::IccPara(0, {1.0}))), Encoding::Linear(), "linear");
  ExpectTag(Icc(test::RgbProfile(test::IccPara(3, test::SrgbPara()))), Encoding::Srgb(),
            "parametric (type 3) = sRGB");
  std::vector<double> srgb4 = test::SrgbPara();
  srgb4.insert(srgb4.end(), {0.0, 0.0});  // e, f
  ExpectTag(Icc(test::RgbProfile(test::IccPara(4, srgb4))), Encoding::Srgb(),
            "parametric (type 4) = sRGB");
  ExpectTag(Icc(test::RgbProfile(test::IccPara(1, {1.8, 1.0, 0.0}))), Encoding::Gamma(1.8),
            "~ gamma 1.8", 0.0011);
  ExpectTag(Icc(test::RgbProfile(test::IccPara(2, {2.2, 1.0, 0.0, 0.0}))), Encoding::Gamma(2.2),
            "~ gamma 2.2", 0.0011);
  // Rec. 709's curve (gamma 1/0.45 with a long linear toe) is none of them.
  ExpectNothing(
      Icc(test::RgbProfile(test::IccPara(3, {1 / 0.45, 1 / 1.099, 0.099 / 1.099, 1 / 4.5, 0.081}))),
      "fits neither", false);
}

TEST_F(EncodingTags, IccGreyProfilesDescriptionsAndChannelsThatDisagree) {
  const Bytes grey = test::IccProfile(
      {{"desc", test::IccMluc(u"Gray Gamma 2.2")}, {"kTRC", test::IccGamma(2.2)}}, "GRAY");
  ExpectTag(Icc(grey), Encoding::Gamma(563.0 / 256), "ICC profile 'Gray Gamma 2.2': TRC gamma");
  const Bytes mixed = test::IccProfile({{"rTRC", test::IccGamma(2.2)},
                                        {"gTRC", test::IccGamma(2.2)},
                                        {"bTRC", test::IccGamma(1.8)}});
  ExpectNothing(Icc(mixed), "but bTRC gamma 1.801", false);
  ExpectNothing(Icc(test::IccProfile({{"desc", test::IccDesc("LUT")}, {"A2B0", Bytes(32, 0)}})),
                "no rTRC", false);
  ExpectNothing(Icc(test::IccProfile({{"kTRC", test::IccGamma(2.2)}}, "CMYK")),
                "colour space 'CMYK'", false);
  // Control characters and non-ASCII bytes in a description are escaped, never printed raw.
  const EncodingTag hostile = Icc(test::RgbProfile(test::IccGamma(2.2), "evil\x1b[31m\n\xff\\"));
  EXPECT_NE(hostile.evidence.find("'evil\\x1B[31m\\x0A\\xFF\\\\'"), std::string::npos)
      << hostile.evidence;
  const EncodingTag wide = Icc(test::IccProfile(
      {{"desc", test::IccMluc(u"caf\u00e9\x07")}, {"kTRC", test::IccCurv({})}}, "GRAY"));
  EXPECT_NE(wide.evidence.find("'caf\\u00E9\\u0007'"), std::string::npos) << wide.evidence;
  for (const std::string& e : {hostile.evidence, wide.evidence})
    for (char c : e)
      EXPECT_TRUE(c >= 0x20 && c < 0x7F) << "raw byte " << int(static_cast<unsigned char>(c));
}

TEST_F(EncodingTags, DamagedIccProfilesSayNothing) {
  Bytes p = test::RgbProfile(test::IccGamma(2.2));
  ExpectNothing(Icc(Bytes(p.begin(), p.begin() + 100)), "ICC profile damaged: only 100 bytes",
                true);
  Bytes lying = p;
  lying[36] = 'x';
  ExpectNothing(Icc(lying), "no 'acsp' signature", true);
  // The tag table points outside the profile.
  Bytes outside = p;
  outside[128 + 4 + 12 + 4] = 0x7F;  // The second entry's offset.
  ExpectNothing(Icc(outside), "runs past the end", true);
  // A tag table claiming a billion entries.
  Bytes huge = p;
  huge[128] = 0x40;
  ExpectNothing(Icc(huge), "tag table of 1073741828 entries runs past", true);
  // Declared larger than the bytes given (a truncated chunk).
  ExpectNothing(Icc(Bytes(p.begin(), p.end() - 8)), "declares", true);
  // A curv claiming more entries than its tag holds.
  Bytes curv = test::IccCurv({1, 2, 3});
  curv[11] = 200;
  ExpectNothing(Icc(test::RgbProfile(curv)), "runs past its tag", true);
}

// ---- Containers and precedence -------------------------------------------------------------

TEST_F(EncodingTags, JpegIccChunksReassembleInSequenceOrderAndWinOverExif) {
  const Bytes profile =
      test::RgbProfile(test::IccTable(1024, test::SrgbDecode), "sRGB IEC61966-2.1");
  ExpectTag(JpegWith(test::IccSegments(profile, 3, {2, 3, 1})), Encoding::Srgb(),
            "ICC profile 'sRGB IEC61966-2.1'");
  // A profile and an Exif that disagree: the profile decides; the evidence says what was not used.
  std::vector<Bytes> both =
      test::IccSegments(test::RgbProfile(test::IccGamma(2.2), "Adobe RGB (1998)"), 1);
  both.push_back(test::ExifSegment(test::ExifBlock(true, 1)));
  const EncodingTag tag = JpegWith(both);
  ExpectTag(tag, Encoding::Gamma(563.0 / 256), "ICC profile 'Adobe RGB (1998)'");
  EXPECT_NE(tag.evidence.find("not used: EXIF ColorSpace 1 (sRGB)"), std::string::npos)
      << tag.evidence;
  // A profile missing a chunk is damaged: it yields to the Exif.
  std::vector<Bytes> partial = test::IccSegments(profile, 3, {1, 3});
  partial.push_back(test::ExifSegment(test::ExifBlock(false, 1)));
  const EncodingTag yielded = JpegWith(partial);
  ExpectTag(yielded, Encoding::Srgb(), "EXIF ColorSpace 1");
  EXPECT_TRUE(yielded.damaged);
  EXPECT_NE(yielded.evidence.find("ignored: ICC profile damaged: APP2 chunk 2 of 3 missing"),
            std::string::npos)
      << yielded.evidence;
  // A sound profile whose curve is no encoding says nothing, even beside an Exif sRGB.
  std::vector<Bytes> unknown = test::IccSegments(
      test::RgbProfile(test::IccTable(64, [](double v) { return v * v * (3 - 2 * v); })), 1);
  unknown.push_back(test::ExifSegment(test::ExifBlock(true, 1)));
  ExpectNothing(JpegWith(unknown), "not used: EXIF ColorSpace 1", false);
}

TEST_F(EncodingTags, PngChunkPrecedenceIccpThenSrgbThenGama) {
  const Bytes srgb = test::PngChunk("sRGB", {0}),
              gama = test::PngChunk("gAMA", test::GamaChunkData(100000));
  const Bytes iccp = test::PngChunk(
      "iCCP",
      test::IccpChunkData("Adobe", test::RgbProfile(test::IccGamma(2.2), "Adobe RGB (1998)")));
  ExpectTag(PngWith({gama}), Encoding::Linear(), "PNG gAMA 100000: gamma 1 (linear)");
  ExpectTag(PngWith({gama, srgb}), Encoding::Srgb(), "PNG sRGB chunk");
  ExpectTag(PngWith({srgb, iccp, gama}), Encoding::Gamma(563.0 / 256),
            "PNG iCCP 'Adobe': ICC profile 'Adobe RGB (1998)'");
  ExpectTag(PngWith({test::PngChunk("cICP", {1, 13, 0, 1}), iccp}), Encoding::Srgb(),
            "PNG cICP transfer 13 (sRGB)");
  // A damaged iCCP (not zlib) yields to the sRGB chunk; one with a bad CRC too.
  Bytes bad = test::IccpChunkData("x", test::RgbProfile(test::IccCurv({})));
  bad.back() ^= 0x55;
  const EncodingTag yielded = PngWith({test::PngChunk("iCCP", bad), srgb});
  ExpectTag(yielded, Encoding::Srgb(), "PNG sRGB chunk; ignored: PNG iCCP 'x' damaged");
  Bytes crc = test::PngChunk("sRGB", {0});
  crc.back() ^= 1;
  ExpectTag(PngWith({crc, gama}), Encoding::Linear(), "ignored: PNG sRGB chunk damaged: bad CRC");
  ExpectNothing(PngWith({test::PngChunk("gAMA", test::GamaChunkData(0))}), "PNG gAMA 0", true);
  // Chunks after the first IDAT are not tags.
  const Bytes plain = PlainPng();
  Bytes late(plain.begin(), plain.end() - 12);  // Before IEND.
  late.insert(late.end(), srgb.begin(), srgb.end());
  late.insert(late.end(), plain.end() - 12, plain.end());
  ExpectNothing(ReadEncodingTag(Write("late.png", late)), "", false);
}

TEST_F(EncodingTags, BrokenContainersAreInputErrorsNamingTheFile) {
  auto expect_error = [&](const std::string& name, const Bytes& bytes, const std::string& problem) {
    const fs::path path = Write(name, bytes);
    try {
      ReadEncodingTag(path);
      ADD_FAILURE() << name << " read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
    }
  };
  // A huge claimed chunk: refused before anything is allocated for it.
  Bytes huge = test::PngChunk("iCCP", {});
  huge[0] = 0x7F, huge[1] = 0xFF, huge[2] = 0xFF, huge[3] = 0xF0;
  expect_error("huge.png", test::WithPngChunks(PlainPng(), {huge}), "claims 2147483636 bytes");
  Bytes over = huge;
  over[0] = 0xFF;
  expect_error("over.png", test::WithPngChunks(PlainPng(), {over}), "at most 2^31 - 1");
  const Bytes png = PlainPng();
  expect_error("cut.png", Bytes(png.begin(), png.begin() + 40), "truncated or corrupt");
  // A JPEG cut inside its Exif segment, one that is not a JPEG, one that ends before its scan.
  const Bytes jpeg =
      test::WithJpegSegments(PlainJpeg(), {test::ExifSegment(test::ExifBlock(true, 1))});
  expect_error("cut.jpg", Bytes(jpeg.begin(), jpeg.begin() + 30), "segment 0xE1");
  expect_error("png.jpg", png, "not a JPEG");
  expect_error("eoi.jpg", {0xFF, 0xD8, 0xFF, 0xD9}, "EOI");
  expect_error("empty.exr", {}, "not an OpenEXR file");
  expect_error("text.tif", {'h', 'e', 'l', 'l', 'o'}, "cannot open TIFF");
  expect_error("x.bmp", {'B', 'M'}, "unsupported image format");
  EXPECT_THROW(ReadEncodingTag(dir_ / "missing.png"), InputError);
}

TEST_F(EncodingTags, TiffFloatIsLinearIntegerSpeaksThroughItsProfile) {
  const Bytes srgb = test::RgbProfile(test::IccPara(3, test::SrgbPara()), "sRGB v4");
  const auto WriteTiff = [](const fs::path& path, int bits, const Bytes& profile) {
    ASSERT_TRUE(test::WriteTiff(path, bits, profile)) << path;
  };
  WriteTiff(dir_ / "f.tif", 32, {});
  ExpectTag(ReadEncodingTag(dir_ / "f.tif"), Encoding::Linear(), "float TIFF: linear");
  WriteTiff(dir_ / "fp.tif", 32, srgb);
  ExpectTag(ReadEncodingTag(dir_ / "fp.tif"), Encoding::Linear(), "float TIFF: linear");
  WriteTiff(dir_ / "i.tif", 16, srgb);
  ExpectTag(ReadEncodingTag(dir_ / "i.tif"), Encoding::Srgb(),
            "ICC profile 'sRGB v4': r, g, b TRC parametric (type 3) = sRGB");
  WriteTiff(dir_ / "plain.tif", 8, {});
  ExpectNothing(ReadEncodingTag(dir_ / "plain.tif"), "", false);
  WriteTiff(dir_ / "bad.tif", 8, Bytes(200, 7));
  ExpectNothing(ReadEncodingTag(dir_ / "bad.tif"), "ICC profile damaged", true);
}

// ---- The real photographs in ../shared/data/real-captures ---------------------------------

// RealRTI's JPEGs carry a JFIF header only (no Exif, no ICC profile); the chrome-ball PNGs
// (converted from TGA) hold no ancillary chunks: none of them says how it encodes light.
TEST(RealCaptureTags, RealPhotographsSayNothingAboutTheirEncoding) {
  const fs::path root = PTM_SHARED_DIR "/data/real-captures";
  if (!fs::is_directory(root)) GTEST_SKIP() << root << " is absent";
  int files = 0;
  for (const char* capture : {"realrti-item1", "realrti-item3", "realrti-item9", "chrome-ball"}) {
    for (const auto& entry : fs::directory_iterator(root / capture)) {
      const std::string ext = LowerExtension(entry.path());
      if (ext != ".jpg" && ext != ".png") continue;
      const EncodingTag tag = ReadEncodingTag(entry.path());
      EXPECT_FALSE(tag.encoding) << entry.path() << ": " << tag.evidence;
      EXPECT_EQ(tag.evidence, "") << entry.path();
      EXPECT_FALSE(tag.damaged) << entry.path();
      ++files;
    }
  }
  EXPECT_EQ(files, 60 + 72 + 48 + 13);
}

}  // namespace
}  // namespace ptm
