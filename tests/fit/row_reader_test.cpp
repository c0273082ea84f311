// Row readers give exactly what decoding the whole image with OpenCV gives, band by band, for
// every format the fit streams, and turn corrupt files into InputError naming the file.
#include "fit/row_reader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "capture/error.h"
#include "capture/image_io.h"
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

void ExpectSameAsOpenCv(const fs::path& path) {
  const cv::Mat whole = ReadImage(path), banded = ReadInBands(path);
  ASSERT_EQ(whole.type(), banded.type()) << path;
  ASSERT_EQ(whole.size(), banded.size()) << path;
  EXPECT_EQ(cv::norm(whole, banded, cv::NORM_INF), 0.0) << path;  // Bit for bit.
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
  cv::Mat rgba = Noise(37, 53, CV_8UC4);
  cv::imwrite((dir / "a.png").string(), rgba);
  WriteExrImage(dir / "c.exr", Noise(37, 53, CV_32FC3));
  for (const char* name : {"c.jpg", "g.jpg", "c.png", "g.png", "c16.png", "g16.png", "c.tif", "a.png", "c.exr"})
    ExpectSameAsOpenCv(dir / name);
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
  // JPEG data cut short: libjpeg, like OpenCV, pads the missing rows and warns; the reader
  // must still deliver every row of the right size rather than crash or read out of bounds.
  EXPECT_EQ(ReadInBands(cut("c.jpg", 3, 0)).size(), cv::Size(64, 64));
  std::ofstream(dir / "junk.png") << "not a png at all";
  EXPECT_THROW(OpenRowReader(dir / "junk.png"), InputError);
  std::ofstream(dir / "junk.jpg") << "not a jpeg";
  EXPECT_THROW(OpenRowReader(dir / "junk.jpg"), InputError);
  EXPECT_THROW(OpenRowReader(dir / "missing.jpg"), InputError);
}

}  // namespace
}  // namespace ptm
