// Our decoders (capture/codecs/row_reader.h) give exactly what OpenCV's imread gives, band by band and
// whole, for every format and depth we read, and turn corrupt files into InputError naming the
// file.
#include "capture/codecs/row_reader.h"

#include <gtest/gtest.h>

#include <png.h>
#include <tiffio.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

cv::Mat Noise(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : CV_MAT_DEPTH(type) == CV_32F ? 1 : 255);
  return m;
}

// Reads the whole file through the row reader in uneven bands.
cv::Mat ReadInBands(const fs::path& path) {
  auto reader = OpenRowReader(path);
  cv::Mat out(reader->height(), reader->width(), reader->type());
  cv::Mat band(7, reader->width(), reader->type());
  for (int r = 0; r < reader->height();) {
    const int n = std::min(band.rows, reader->height() - r);
    reader->ReadRows(n, &band);
    band.rowRange(0, n).copyTo(out.rowRange(r, r + n));
    r += n;
  }
  EXPECT_THROW(reader->ReadRows(1, &band), InputError);  // Past the last row.
  return out;
}

// OpenCV's reading of the file, alpha dropped as ours drops it; EXR through our own reader
// (Debian's OpenCV may lack EXR), which the EXR test checks against the written values.
cv::Mat OpenCvReading(const fs::path& path) {
  if (LowerExtension(path) == ".exr") return ReadImage(path);
  cv::Mat m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  return m;
}

void ExpectSameAsOpenCv(const fs::path& path) {
  const cv::Mat reference = OpenCvReading(path), whole = ReadImage(path), banded = ReadInBands(path);
  ASSERT_FALSE(reference.empty()) << path;
  for (const cv::Mat* ours : {&whole, &banded}) {
    ASSERT_EQ(reference.type(), ours->type()) << path;
    ASSERT_EQ(reference.size(), ours->size()) << path;
    EXPECT_EQ(cv::norm(reference, *ours, cv::NORM_INF), 0.0) << path;  // Bit for bit.
  }
}

// A float RGB TIFF (IEEE samples, uncompressed) through libtiff, as raw converters write them:
// OpenCV writes float TIFF in LogLuv coding instead, which we refuse.
void WriteFloatTiff(const fs::path& path, const cv::Mat& bgr) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, bgr.cols);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, bgr.rows);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 3);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 32);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  for (int r = 0; r < rgb.rows; ++r) TIFFWriteScanline(t, rgb.ptr<float>(r), r, 0);
  TIFFClose(t);
}

// An Adam7-interlaced 8-bit RGB PNG through libpng (OpenCV cannot write one).
void WriteInterlacedPng(const fs::path& path, const cv::Mat& bgr) {
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, bgr.cols, bgr.rows, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_ADAM7,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_bgr(png);
  std::vector<png_bytep> rows(bgr.rows);
  for (int r = 0; r < bgr.rows; ++r) rows[r] = const_cast<png_bytep>(bgr.ptr<png_byte>(r));
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

TEST(RowReader, EveryFormatMatchesWholeImageDecoding) {
  test::TempDir dir;
  const cv::Mat colour = Noise(37, 53, CV_8UC3), grey = Noise(37, 53, CV_8UC1);
  cv::imwrite((dir / "c.jpg").string(), colour, {cv::IMWRITE_JPEG_QUALITY, 90});
  cv::imwrite((dir / "g.jpg").string(), grey);
  cv::imwrite((dir / "c.png").string(), colour);
  cv::imwrite((dir / "g.png").string(), grey);
  cv::imwrite((dir / "c16.png").string(), Noise(37, 53, CV_16UC3));
  cv::imwrite((dir / "g16.png").string(), Noise(37, 53, CV_16UC1));
  cv::imwrite((dir / "c.tif").string(), colour);
  cv::imwrite((dir / "g.tif").string(), grey);
  cv::imwrite((dir / "c16.tif").string(), Noise(37, 53, CV_16UC3));
  cv::imwrite((dir / "g16.tif").string(), Noise(37, 53, CV_16UC1));
  WriteFloatTiff(dir / "f.tif", Noise(37, 53, CV_32FC3));
  cv::imwrite((dir / "a.tif").string(), Noise(37, 53, CV_8UC4));
  cv::imwrite((dir / "a.png").string(), Noise(37, 53, CV_8UC4));
  WriteInterlacedPng(dir / "i.png", colour);
  const cv::Mat exr = Noise(37, 53, CV_32FC3);
  WriteExrImage(dir / "c.exr", exr);
  EXPECT_EQ(cv::norm(ReadImage(dir / "c.exr"), exr, cv::NORM_INF), 0.0);
  for (const char* name : {"c.jpg", "g.jpg", "c.png", "g.png", "c16.png", "g16.png", "c.tif", "g.tif", "c16.tif",
                           "g16.tif", "f.tif", "a.tif", "a.png", "i.png", "c.exr"})
    ExpectSameAsOpenCv(dir / name);
}

TEST(RowReader, JpegInMemoryDecodesAsTheFile) {
  test::TempDir dir;
  cv::imwrite((dir / "c.jpg").string(), Noise(40, 24, CV_8UC3));
  std::ifstream in(dir / "c.jpg", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto reader = OpenJpegMemory(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "plane 0");
  EXPECT_EQ(cv::norm(ReadAllRows(*reader), ReadImage(dir / "c.jpg"), cv::NORM_INF), 0.0);
  // Forced to grey: the luma, as OpenCV's IMREAD_GRAYSCALE decodes it.
  auto grey = OpenJpegMemory(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "plane 0", true);
  EXPECT_EQ(cv::norm(ReadAllRows(*grey), cv::imread((dir / "c.jpg").string(), cv::IMREAD_GRAYSCALE), cv::NORM_INF), 0.0);
  try {
    OpenJpegMemory(reinterpret_cast<const uint8_t*>(bytes.data()), 20, "plane 3");
    ADD_FAILURE() << "a cut JPEG header was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("plane 3"), std::string::npos) << e.what();
  }
}

// Our JPEG source reads 64 KiB at a time: a photograph of several buffers, with marker
// segments the decoder skips across buffer boundaries, decodes as OpenCV decodes it, and one
// cut short after several buffers, or empty, is an error naming the file.
TEST(RowReader, JpegAcrossManySourceBuffersAndSkippedMarkers) {
  test::TempDir dir;
  const fs::path plain = dir / "plain.jpg";
  cv::imwrite(plain.string(), Noise(480, 640, CV_8UC3), {cv::IMWRITE_JPEG_QUALITY, 98});
  std::ifstream in(plain, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), size_t{3} << 16);
  // Two application segments of 65,535 bytes right after SOI: skipped, each across a buffer end.
  std::string with_markers = bytes.substr(0, 2);
  for (int m = 0; m < 2; ++m) {
    with_markers += "\xFF\xEF\xFF\xFF";  // APP15, length 65535 (the two length bytes included).
    with_markers += std::string(65533, static_cast<char>('a' + m));
  }
  with_markers += bytes.substr(2);
  const fs::path marked = dir / "marked.jpg";
  std::ofstream(marked, std::ios::binary) << with_markers;
  const cv::Mat reference = OpenCvReading(plain);
  EXPECT_EQ(cv::norm(ReadInBands(plain), reference, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(ReadInBands(marked), reference, cv::NORM_INF), 0);

  const fs::path cut = dir / "cut.jpg";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  const fs::path empty = dir / "empty.jpg";
  std::ofstream(empty, std::ios::binary).flush();
  for (const fs::path& broken : {cut, empty}) {
    try {
      ReadInBands(broken);
      ADD_FAILURE() << "accepted " << broken;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(broken.filename().string()), std::string::npos) << e.what();
    }
  }
}

TEST(RowReader, CorruptFilesAreInputErrorsNamingTheFile) {
  test::TempDir dir;
  cv::imwrite((dir / "c.jpg").string(), Noise(64, 64, CV_8UC3));
  cv::imwrite((dir / "c.png").string(), Noise(64, 64, CV_8UC3));
  auto cut = [&](const char* name, size_t keep_divisor, size_t keep_min) {
    std::ifstream in(dir / name, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const size_t keep = std::max(keep_min, bytes.size() / keep_divisor);
    const fs::path broken = dir / ("cut_" + std::to_string(keep) + "_" + name);
    std::ofstream(broken, std::ios::binary) << bytes.substr(0, keep);
    return broken;
  };
  // Headers cut short, and PNG data cut short: errors that name the file.
  for (const fs::path& broken : {cut("c.jpg", 1000000, 10), cut("c.png", 1000000, 10), cut("c.png", 3, 0)}) {
    try {
      ReadInBands(broken);
      ADD_FAILURE() << "accepted " << broken;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(broken.filename().string()), std::string::npos) << e.what();
    }
  }
  // JPEG data cut short: libjpeg (and OpenCV) would pad the missing rows with grey and only
  // warn; a fit would take them for measurements, so ours is an error naming the file.
  const fs::path short_jpeg = cut("c.jpg", 3, 0);
  try {
    ReadInBands(short_jpeg);
    ADD_FAILURE() << "accepted " << short_jpeg;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(short_jpeg.filename().string()), std::string::npos) << e.what();
  }
  std::ofstream(dir / "junk.tif") << "II*\0 not really a tiff";
  EXPECT_THROW(OpenRowReader(dir / "junk.tif"), InputError);
  std::ofstream(dir / "picture.bmp") << "BM";
  try {
    OpenRowReader(dir / "picture.bmp");
    ADD_FAILURE() << "accepted a .bmp";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unsupported image format"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "junk.png") << "not a png at all";
  EXPECT_THROW(OpenRowReader(dir / "junk.png"), InputError);
  std::ofstream(dir / "junk.jpg") << "not a jpeg";
  EXPECT_THROW(OpenRowReader(dir / "junk.jpg"), InputError);
  EXPECT_THROW(OpenRowReader(dir / "missing.jpg"), InputError);
}

}  // namespace
}  // namespace ptm
