#include "tests/support/test_support.h"

#include <atomic>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>

#include "capture/codecs/image_io.h"

namespace ptm::test {
namespace fs = std::filesystem;

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = fs::temp_directory_path() /
          ("ptmkit_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof(buffer), pipe)) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::vector<Eigen::Vector3d> HemisphereLights(int count, double lo, double hi) {
  // A spiral with equal steps in sin(elevation), golden-angle azimuths.
  std::vector<Eigen::Vector3d> lights;
  const double s_lo = std::sin(lo * std::numbers::pi / 180), s_hi = std::sin(hi * std::numbers::pi / 180);
  for (int i = 0; i < count; ++i) {
    const double z = s_lo + (s_hi - s_lo) * (i + 0.5) / count;
    const double r = std::sqrt(1 - z * z), a = i * std::numbers::pi * (3 - std::sqrt(5.0));
    lights.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return lights;
}

std::vector<Eigen::Vector3d> RingLights(int count, double elevation_deg) {
  std::vector<Eigen::Vector3d> lights;
  const double e = elevation_deg * std::numbers::pi / 180;
  for (int i = 0; i < count; ++i) {
    const double a = 2 * std::numbers::pi * i / count;
    lights.emplace_back(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  }
  return lights;
}

Model RandomModel(int width, int height, Basis basis, Factoring factoring, unsigned seed, float lo, float hi) {
  Model m;
  m.width = width;
  m.height = height;
  m.basis = basis;
  m.factoring = factoring;
  m.Allocate();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi), c(0.2f, 0.9f);
  for (float& v : m.coeffs) v = u(rng);
  for (float& v : m.chroma) v = c(rng);
  return m;
}

std::vector<fs::path> WriteImages(const fs::path& dir, int width, int height, const std::vector<Eigen::Vector3d>& lights,
                                  const ColourFn& colour, const std::string& extension) {
  fs::create_directories(dir);
  std::vector<fs::path> paths;
  for (size_t i = 0; i < lights.size(); ++i) {
    cv::Mat image(height, width, CV_32FC3);
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) {
        float rgb[3];
        colour(r, c, lights[i], rgb);
        image.at<cv::Vec3f>(r, c) = cv::Vec3f(rgb[2], rgb[1], rgb[0]);
      }
    char name[32];
    std::snprintf(name, sizeof(name), "img_%03zu%s", i, extension.c_str());
    fs::path path = dir / name;
    if (extension == ".exr") {
      WriteExrImage(path, image);
    } else {
      cv::Mat out;
      image.convertTo(out, CV_8U, 255.0);
      cv::imwrite(path.string(), out);
    }
    paths.push_back(path);
  }
  return paths;
}

std::vector<fs::path> WriteModelImages(const fs::path& dir, const Model& model, const std::vector<Eigen::Vector3d>& lights,
                                       const std::string& extension) {
  return WriteImages(dir, model.width, model.height, lights,
                     [&](int r, int c, const Eigen::Vector3d& light, float* rgb) {
                       float w[kMaxLightWeights];
                       EvalLightWeights(model, light, w);
                       EvalPixel(model, static_cast<size_t>(r) * model.width + c, w, rgb);
                     }, extension);
}

double MaxRenderDifference(const Model& a, const Model& b, const std::vector<Eigen::Vector3d>& lights) {
  double worst = 0;
  for (const Eigen::Vector3d& light : lights) {
    float wa[kMaxLightWeights], wb[kMaxLightWeights];
    EvalLightWeights(a, light, wa);
    EvalLightWeights(b, light, wb);
    for (size_t p = 0; p < a.Pixels(); ++p) {
      float ca[3], cb[3];
      EvalPixel(a, p, wa, ca);
      EvalPixel(b, p, wb, cb);
      for (int c = 0; c < a.channels; ++c) worst = std::max(worst, static_cast<double>(std::abs(ca[c] - cb[c])));
    }
  }
  return worst;
}

}  // namespace ptm::test
