// The native model file: exact round trips for every basis and factoring, versioning, and bad
// files rejected with the file's name.
#include "model/model_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <gtest/gtest.h>

#include <fstream>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

TEST(NativeModel, RoundTripIsBitExactForEveryKind) {
  test::TempDir dir;
  for (Basis b : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16})
    for (Factoring f : {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane}) {
      Model m = test::RandomModel(11, 6, b, f, 5);
      m.value_max = 65535;
      m.linear_light = f == Factoring::kLength;
      WriteNativeModel(dir / "m.exr", m);
      const Model back = ReadModel(dir / "m.exr");
      EXPECT_EQ(back.basis, b);
      EXPECT_EQ(back.factoring, f);
      EXPECT_EQ(back.value_max, 65535);
      EXPECT_EQ(back.linear_light, m.linear_light);
      EXPECT_TRUE(back.coeffs == m.coeffs) << BasisName(b) << " " << FactoringName(f);
      EXPECT_TRUE(back.chroma == m.chroma);
    }
}

// Our models are written uncompressed, but a model another tool recompressed (or an earlier
// ptmkit wrote with ZIP) must read the same.
void Recompress(const fs::path& src, const fs::path& dst, Imf::Compression compression) {
  Imf::InputFile in(src.c_str());
  Imf::Header header = in.header();
  header.compression() = compression;
  const Imath::Box2i window = header.dataWindow();
  const int w = window.max.x - window.min.x + 1, h = window.max.y - window.min.y + 1;
  std::vector<std::vector<float>> planes;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) planes.emplace_back(size_t(w) * h);
  Imf::FrameBuffer fb;
  size_t plane = 0;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it, ++plane)
    fb.insert(it.name(), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[plane].data()), sizeof(float),
                                    sizeof(float) * w));
  in.setFrameBuffer(fb);
  in.readPixels(window.min.y, window.max.y);
  Imf::OutputFile out(dst.c_str(), header);
  out.setFrameBuffer(fb);
  out.writePixels(h);
}

TEST(NativeModel, CompressedModelsReadTheSame) {
  test::TempDir dir;
  const Model m = test::RandomModel(13, 7, Basis::kHsh9, Factoring::kMalzbender, 3);
  WriteNativeModel(dir / "plain.exr", m);
  for (Imf::Compression c : {Imf::ZIP_COMPRESSION, Imf::PIZ_COMPRESSION, Imf::RLE_COMPRESSION}) {
    Recompress(dir / "plain.exr", dir / "packed.exr", c);
    const Model back = ReadModel(dir / "packed.exr");
    EXPECT_TRUE(back.coeffs == m.coeffs) << "compression " << c;
    EXPECT_TRUE(back.chroma == m.chroma) << "compression " << c;
  }
}

TEST(NativeModel, GreyModelsRoundTrip) {
  test::TempDir dir;
  Model m = test::RandomModel(4, 3, Basis::kHsh9, Factoring::kRgb, 1);
  m.channels = 1;
  m.Allocate();
  for (size_t i = 0; i < m.coeffs.size(); ++i) m.coeffs[i] = 0.01f * static_cast<float>(i);
  WriteNativeModel(dir / "g.exr", m);
  const Model back = ReadModel(dir / "g.exr");
  EXPECT_EQ(back.channels, 1);
  EXPECT_TRUE(back.coeffs == m.coeffs);
}

TEST(NativeModel, BadFilesAreInputErrorsNamingTheFile) {
  test::TempDir dir;
  WriteNativeModel(dir / "good.exr", test::RandomModel(8, 8, Basis::kPtm, Factoring::kRgb, 2));
  std::ifstream in(dir / "good.exr", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir / "garbage.exr") << "definitely not an OpenEXR file";
  std::ofstream(dir / "cut.exr", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::ofstream(dir / "header.exr", std::ios::binary) << bytes.substr(0, 40);
  std::ofstream(dir / "model.xyz") << "x";
  for (const char* name : {"garbage.exr", "cut.exr", "header.exr", "model.xyz", "missing.exr"}) {
    try {
      ReadModel(dir / name);
      ADD_FAILURE() << "accepted " << name;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST(NativeModel, ImagesThatAreNotModelsAreRejected) {
  test::TempDir dir;
  WriteExrImage(dir / "photo.exr", cv::Mat(4, 4, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)));
  try {
    ReadModel(dir / "photo.exr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a ptmkit model"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ptm
