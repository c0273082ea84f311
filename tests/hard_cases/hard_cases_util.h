// Shared by the hard-case suite: the smallest simulated scene a case needs, run through the
// simulator's library entry point, and measurements of a fitted model at arbitrary lights.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "capture/manifest.h"
#include "capture/sim/simulate.h"
#include "fit/fitter.h"
#include "model/model.h"

namespace ptm::hard {

inline constexpr const char* kPlainAlbedo = R"({"color": [0.6, 0.5, 0.4]})";

// A scene text: `width` x `height`, `albedo` (a JSON object), one bump (so normals vary), the
// given JSON light set, and `extra` top-level keys (a JSON fragment, may be empty).
inline std::string Scene(const std::string& lights, const std::string& extra = "",
                         const std::string& albedo = kPlainAlbedo, int width = 24,
                         int height = 16) {
  std::ostringstream s;
  s << R"({"format": "ptmkit-scene", "format_version": 1, "image": {"width": )" << width
    << R"(, "height": )" << height << R"(}, "seed": 9,
      "surface": {"features": [{"type": "bump", "center_px": [)"
    << width / 2 << ", " << height / 2 << R"(], "sigma_px": 4, "height_px": 3}]},
      "albedo": )"
    << albedo << R"(, "lights": )" << lights;
  if (!extra.empty()) s << ", " << extra;
  s << "}";
  return s.str();
}

// Writes `scene` as dir/<name>.json and simulates it into dir/<name>; returns the manifest.
inline std::filesystem::path Simulate(const std::filesystem::path& dir, const std::string& scene,
                                      const std::string& name = "sim") {
  const std::filesystem::path path = dir / (name + ".json");
  std::ofstream(path) << scene;
  SimulateOptions options;
  options.quiet = true;
  return ptm::Simulate(path, dir / name, options).capture_path;
}

// A JSON "list" light set from directions.
inline std::string ListLights(const std::vector<Eigen::Vector3d>& directions) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"type": "list", "directions": [)";
  for (size_t i = 0; i < directions.size(); ++i)
    s << (i ? ", " : "") << "[" << directions[i].x() << ", " << directions[i].y() << ", "
      << directions[i].z() << "]";
  s << "]}";
  return s.str();
}

inline Eigen::Vector3d FromAzEl(double az_deg, double el_deg) {
  const double a = az_deg * std::numbers::pi / 180, e = el_deg * std::numbers::pi / 180;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

// Fits the capture's images with its lights (what `ptm fit capture.json` does).
inline FitSummary FitCapture(const std::filesystem::path& capture_path, FitOptions options,
                             Model* model) {
  const Capture capture = ReadCapture(capture_path);
  std::vector<std::filesystem::path> images;
  for (const CaptureImage& im : capture.images) images.push_back(im.path);
  options.quiet = true;
  return FitModel(images, capture.LightsInObject(capture_path.string()), options, model);
}

// Lights over the whole upper hemisphere, down to 1 degree above the horizon: where a viewer's
// user may drag the light, far from the capture lights in the degenerate cases.
inline std::vector<Eigen::Vector3d> ViewerLights() {
  std::vector<Eigen::Vector3d> lights;
  for (double el : {1.0, 10.0, 30.0, 60.0, 90.0})
    for (double az = 0; az < 360; az += 30) lights.push_back(FromAzEl(az, el));
  return lights;
}

// Largest |value| of any pixel and channel of the model rendered at any of `lights`, or
// infinity when a value is not finite.
inline double LargestRender(const Model& model, const std::vector<Eigen::Vector3d>& lights) {
  double largest = 0;
  for (const Eigen::Vector3d& l : lights) {
    float w[kMaxTerms];
    EvalBasis(model.basis, l, w);
    for (size_t p = 0; p < model.Pixels(); ++p) {
      float rgb[3];
      EvalPixel(model, p, w, rgb);
      for (int c = 0; c < model.channels; ++c) {
        if (!std::isfinite(rgb[c])) return INFINITY;
        largest = std::max(largest, static_cast<double>(std::abs(rgb[c])));
      }
    }
  }
  return largest;
}

inline bool AllFinite(const Model& model) {
  for (float v : model.coeffs)
    if (!std::isfinite(v)) return false;
  for (float v : model.chroma)
    if (!std::isfinite(v)) return false;
  return true;
}

// Reports the light matrix's condition number with the test's result (ctest --output-on-failure
// and the XML report show it).
inline void ReportCondition(const FitSummary& s) {
  ::testing::Test::RecordProperty("condition_number", std::to_string(s.solve.condition));
  ::testing::Test::RecordProperty("basis", BasisName(s.basis));
  std::printf("  [%s] basis %s, condition number %.3g, lambda %.3g, residual max %.3g\n",
              ::testing::UnitTest::GetInstance()->current_test_info()->name(),
              BasisName(s.basis).c_str(), s.solve.condition, s.solve.lambda, s.residual_max);
}

}  // namespace ptm::hard
