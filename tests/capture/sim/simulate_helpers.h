// Helpers shared by the simulator's test files (one simulate_test binary): a temporary folder,
// the smallest scene text, running it, and reading images back as float RGB.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/sim/simulate.h"

namespace ptm::sim_test {
namespace fs = std::filesystem;

// One 8-bit step, half of it being the rounding error of a correctly rounded value.
inline constexpr double kHalf8 = 0.5 / 255;
inline constexpr double kHalf16 = 0.5 / 65535;
// Float arithmetic in the renderer (single precision shading of unit vectors).
inline constexpr double kFloat = 2e-6;

// A fresh folder under the system temp dir, named after the test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        fs::temp_directory_path() / ("ptm_simulate_" + std::string(info->name()) + "_" +
                                     std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

// A 64x48 scene with the given lights and extra top-level keys (a JSON fragment, may be empty).
inline std::string Scene(const std::string& lights, const std::string& extra, int width = 64,
                         int height = 48) {
  std::ostringstream s;
  s << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": )" << width
    << R"(, "height": )" << height << R"(}, "lights": )" << lights;
  if (!extra.empty()) s << ", " << extra;
  s << "}";
  return s.str();
}

inline fs::path WriteScene(const TempDir& dir, const std::string& text,
                           const std::string& name = "scene.json") {
  fs::path path = dir / name;
  std::ofstream(path) << text;
  return path;
}

inline SimulateSummary RunScene(const TempDir& dir, const std::string& text,
                                const std::string& out = "out") {
  SimulateOptions options;
  options.quiet = true;
  return Simulate(WriteScene(dir, text, out + ".json"), dir / out, options);
}

// Simulating the scene `text` must throw InputError whose message contains `needle` (the key).
inline void ExpectSceneTextError(const std::string& text, const std::string& needle) {
  TempDir dir;
  try {
    RunScene(dir, text);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// Reads an image as float RGB in full-scale units (so 8-bit, 16-bit and EXR compare alike).
inline cv::Mat ReadRgb(const fs::path& path) {
  cv::Mat image = ReadImage(path), rgb;
  image.convertTo(rgb, CV_32F, 1.0 / FullScale(image.depth()));
  if (rgb.channels() == 3) cv::cvtColor(rgb, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

inline Eigen::Vector3d At(const cv::Mat& rgb, int row, int col) {
  cv::Vec3f v = rgb.at<cv::Vec3f>(row, col);
  return {v[0], v[1], v[2]};
}

}  // namespace ptm::sim_test
