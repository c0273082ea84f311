#include "apps/cli_util.h"

#include "capture/base/memory.h"
#include "model/model_io.h"

#include <atomic>
#include <cctype>
#include <cmath>
#include <locale>
#include <numbers>
#include <sstream>

#include "capture/base/error.h"

namespace ptm::cli {
namespace {
std::atomic<bool> g_quiet{false};

bool LooksNegativeNumber(const std::string& s) {
  return s.size() >= 2 && s[0] == '-' && (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.');
}

std::vector<double> SplitNumbers(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string token;
  while (std::getline(in, token, ',')) {
    std::istringstream t(token);
    t.imbue(std::locale::classic());
    double v;
    t >> v;
    if (!t || !(t >> std::ws).eof() || !std::isfinite(v)) return {};
    values.push_back(v);
  }
  return values;
}
}  // namespace

std::vector<std::string> NormaliseArgs(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (i + 1 < argc && a.rfind("--", 0) == 0 && a.find('=') == std::string::npos &&
        LooksNegativeNumber(argv[i + 1])) {
      out.push_back(a + "=" + argv[++i]);
    } else {
      out.push_back(a);
    }
  }
  return out;
}

void AddQuietFlag(CLI::App* command) {
  command->add_flag_callback("-q,--quiet", [] { g_quiet = true; }, "No progress output on stderr");
}

bool QuietRequested() { return g_quiet; }

cv::Rect ParseRegion(const std::string& text, const std::string& option) {
  std::stringstream in(text);
  in.imbue(std::locale::classic());
  int v[4];
  char comma;
  if (!(in >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3]) || !(in >> std::ws).eof() ||
      v[2] <= 0 || v[3] <= 0)
    throw UsageError(option + " '" + text + "': give x,y,width,height in pixels (e.g. 300,0,100,80)");
  return {v[0], v[1], v[2], v[3]};
}

Eigen::Vector3d ParseLight(const std::string& text) {
  const std::string usage = "light '" + text +
                            "' not understood: give x,y,z (e.g. -0.3,0.5,0.8), lu,lv (e.g. 0.5,0.3) "
                            "or az=DEG,el=DEG (e.g. az=30,el=45)";
  if (text.rfind("az=", 0) == 0) {
    size_t comma = text.find(",el=");
    if (comma == std::string::npos) throw UsageError(usage);
    std::vector<double> az = SplitNumbers(text.substr(3, comma - 3));
    std::vector<double> el = SplitNumbers(text.substr(comma + 4));
    if (az.size() != 1 || el.size() != 1 || el[0] < -90 || el[0] > 90) throw UsageError(usage);
    double a = az[0] * std::numbers::pi / 180, e = el[0] * std::numbers::pi / 180;
    return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
  }
  std::vector<double> v = SplitNumbers(text);
  if (v.size() == 2) {
    double r2 = v[0] * v[0] + v[1] * v[1];
    if (r2 > 1.0 + 1e-9) throw UsageError("light lu,lv '" + text + "' lies outside the unit disc");
    return {v[0], v[1], std::sqrt(std::max(0.0, 1.0 - r2))};
  }
  if (v.size() != 3) throw UsageError(usage);
  Eigen::Vector3d d(v[0], v[1], v[2]);
  if (d.norm() < 1e-12) throw UsageError("light '" + text + "' has zero length");
  return d.normalized();
}

std::string FormatSeconds(double seconds) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(seconds < 10 ? 2 : 1);
  out << std::fixed << seconds << " s";
  return out.str();
}

Model ReadModelWithinMemory(const std::string& path, const std::string& command, uint64_t extra_bytes_per_pixel) {
  const Model shape = ReadModelShape(path);
  const uint64_t floats = shape.Pixels() * (shape.FloatsPerPixel() + (shape.factoring == Factoring::kRgb ? 0 : 3));
  const uint64_t needed =
      std::max(ModelReadBytes(shape, path), floats * sizeof(float) + shape.Pixels() * extra_bytes_per_pixel);
  CheckMemory(path, command + " of this " + std::to_string(shape.width) + "x" + std::to_string(shape.height) + " " +
                        shape.KindName() + " " + FactoringName(shape.factoring) + " model (" +
                        MiB(floats * sizeof(float)) + " of coefficients)",
              needed);
  return ReadModel(path);
}

}  // namespace ptm::cli
