// Our image writers (capture/codecs/image_write.cpp, libpng/libjpeg) produce files OpenCV's imread
// decodes to the pixels written (PNG, EXR exactly; JPEG as OpenCV's own encoder at the same
// quality would), refuse what a format cannot hold, and leave no file behind when they fail.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

cv::Mat Pattern(int type) {
  cv::Mat m(29, 41, type);
  cv::randu(m, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : CV_MAT_DEPTH(type) == CV_32F ? 4 : 255);
  return m;
}

TEST(ImageWrite, PngRoundTripsExactlyThroughOpenCv) {
  test::TempDir dir;
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
    const cv::Mat image = Pattern(type);
    std::string name = "p";
    name += std::to_string(type);
    name += ".png";  // Not one expression: GCC 12's -Wrestrict misfires on it.
    const fs::path path = dir / name;
    WriteImageAtomic(path, image);
    const cv::Mat back = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.type(), type);
    EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0) << "type " << type;
  }
}

TEST(ImageWrite, JpegMatchesOpenCvsEncoderAtTheSameQuality) {
  test::TempDir dir;
  for (int type : {CV_8UC1, CV_8UC3}) {
    const cv::Mat image = Pattern(type);
    WriteImageAtomic(dir / "ours.jpg", image, 90);
    cv::imwrite((dir / "opencv.jpg").string(), image, {cv::IMWRITE_JPEG_QUALITY, 90});
    const cv::Mat ours = cv::imread((dir / "ours.jpg").string(), cv::IMREAD_UNCHANGED);
    const cv::Mat theirs = cv::imread((dir / "opencv.jpg").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ours.type(), type);
    // Both are libjpeg with its default 4:2:0 sampling and the same quality tables.
    EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
  }
  // Quality is honoured: a lower quality gives a smaller file.
  WriteImageAtomic(dir / "q30.jpg", Pattern(CV_8UC3), 30);
  WriteImageAtomic(dir / "q95.jpg", Pattern(CV_8UC3), 95);
  EXPECT_LT(fs::file_size(dir / "q30.jpg"), fs::file_size(dir / "q95.jpg"));
}

TEST(ImageWrite, ExrRoundTripsFloats) {
  test::TempDir dir;
  const cv::Mat image = Pattern(CV_32FC3);
  WriteImageAtomic(dir / "f.exr", image);
  EXPECT_EQ(cv::norm(ReadImage(dir / "f.exr"), image, cv::NORM_INF), 0.0);
}

TEST(ImageWrite, RefusesWhatTheFormatCannotHoldAndLeavesNoFile) {
  test::TempDir dir;
  const std::vector<std::pair<std::string, int>> bad = {
      {"a.jpg", CV_16UC3}, {"b.png", CV_32FC3}, {"c.exr", CV_8UC3}, {"d.bmp", CV_8UC3}, {"e.jpg", CV_8UC4}};
  for (const auto& [name, type] : bad) {
    try {
      WriteImageAtomic(dir / name, Pattern(type));
      ADD_FAILURE() << "wrote " << name;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(fs::is_empty(dir.path())) << "a refused write left a file behind";
  // A folder that does not exist: an error naming the file, nothing written.
  EXPECT_THROW(WriteImageAtomic(dir / "missing" / "x.png", Pattern(CV_8UC3)), InputError);
}

}  // namespace
}  // namespace ptm
