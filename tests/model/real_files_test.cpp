// Reads the third-party files in ../shared/data/real (formats.md) and compares our default render
// with RTIViewer 1.1's at light (0.5, 0.3, sqrt(1 - 0.5^2 - 0.3^2)). Skips when the folder is
// absent: the files are never copied into the project.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <istream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <streambuf>

#include "capture/base/error.h"
#include "model/ptm_format.h"
#include "model/rti_format.h"
#include "render/cpu_render.h"

namespace ptm {
namespace {

namespace fs = std::filesystem;

const fs::path kRealDir = PTM_SHARED_DIR "/data/real";

// The target: the mean absolute difference from RTIViewer's render, over all pixels and
// channels, at most 1.5 of 255 levels. RTIViewer truncates its output to an integer level where
// RenderToImage rounds, which alone costs about 0.5 on average (at most 1); a decoding error
// moves whole regions by many levels.
constexpr double kMaxMeanLevels = 1.5;

// A stream over bytes we already hold, so cutting a 4 MB file thousands of times copies nothing.
struct MemoryBuffer : std::streambuf {
  MemoryBuffer(const char* data, size_t size) {
    char* p = const_cast<char*>(data);
    setg(p, p, p + size);
  }
};

struct Difference {
  double mean = 0;
  double max = 0;
};

Difference CompareWithReference(const Model& model, const fs::path& reference) {
  RenderOptions options;
  options.light_in_object = Eigen::Vector3d(0.5, 0.3, std::sqrt(1 - 0.25 - 0.09));
  const cv::Mat ours = RenderToImage(RenderModel(model, options), model);  // BGR, 8-bit.
  const cv::Mat theirs = cv::imread(reference.string(), cv::IMREAD_COLOR);
  EXPECT_FALSE(theirs.empty()) << reference;
  EXPECT_EQ(ours.size(), theirs.size());
  EXPECT_EQ(ours.type(), theirs.type());
  Difference d;
  if (theirs.empty() || ours.size() != theirs.size() || ours.type() != theirs.type()) return d;
  cv::Mat diff;
  cv::absdiff(ours, theirs, diff);
  const cv::Scalar per_channel = cv::mean(diff);
  d.mean = (per_channel[0] + per_channel[1] + per_channel[2]) / 3;
  cv::minMaxLoc(diff.reshape(1), nullptr, &d.max);
  std::printf("%s: mean |difference| %.4f levels, max %.0f\n", reference.filename().c_str(), d.mean,
              d.max);
  return d;
}

TEST(RealFiles, Tablet1PtmRendersLikeRtiViewer) {
  const fs::path file = kRealDir / "tablet1.ptm";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
  const Model model = ReadPtm(file);
  EXPECT_EQ(model.width, 512);
  EXPECT_EQ(model.height, 512);
  EXPECT_EQ(model.factoring, Factoring::kMalzbender);
  const Difference d = CompareWithReference(model, kRealDir / "reference/tablet1_lu0.5_lv0.3.png");
  EXPECT_LE(d.mean, kMaxMeanLevels);
}

TEST(RealFiles, VaseRtiRendersLikeRtiViewer) {
  const fs::path file = kRealDir / "vase.rti";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
  const Model model = ReadRti(file);
  EXPECT_EQ(model.width, 320);
  EXPECT_EQ(model.height, 470);
  EXPECT_EQ(model.basis, Basis::kHsh9);
  const Difference d = CompareWithReference(model, kRealDir / "reference/vase_lu0.5_lv0.3.png");
  EXPECT_LE(d.mean, kMaxMeanLevels);
}

TEST(RealFiles, DescribeSummarisesTheHeaders) {
  if (!fs::exists(kRealDir / "tablet1.ptm")) GTEST_SKIP() << kRealDir << " is absent";
  EXPECT_EQ(DescribePtm(kRealDir / "tablet1.ptm"), "PTM_1.2 PTM_FORMAT_JPEG_LRGB 512x512");
  EXPECT_EQ(DescribeRti(kRealDir / "vase.rti"),
            "RTI HSH 320x470, 9 terms, 3 colours, 1 byte per term");
}

// Every proper prefix of a real file is a truncated file: the reader must say so, never crash.
// (A sample of cut points: every byte of the header, then every 997th byte.)
TEST(RealFiles, TruncatedRealFilesThrowInputError) {
  for (const char* name : {"tablet1.ptm", "vase.rti"}) {
    const fs::path file = kRealDir / name;
    if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool ptm = fs::path(name).extension() == ".ptm";
    for (size_t cut = 0; cut < bytes.size(); cut += cut < 400 ? 1 : 997) {
      MemoryBuffer buffer(bytes.data(), cut);
      std::istream part(&buffer);
      try {
        if (ptm)
          ReadPtm(part, "cut.ptm", cut);
        else
          ReadRti(part, "cut.rti", cut);
        ADD_FAILURE() << name << " cut at " << cut << " was accepted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("cut."), std::string::npos) << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace ptm
