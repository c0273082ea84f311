// DescribeFile: `ptm info`'s one-paragraph summaries.
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "capture/base/error.h"
#include "capture/codecs/encoding_tags.h"
#include "capture/codecs/image_io.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "model/compact_model.h"
#include "model/model_io.h"
#include "model/rti_format.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
double ElevationDeg(const Eigen::Vector3d& d) { return std::asin(std::clamp(d.z(), -1.0, 1.0)) * 180 / std::numbers::pi; }

std::string DescribeLights(const std::vector<Eigen::Vector3d>& lights) {
  if (lights.empty()) return "no lights";
  double lo = 90, hi = -90;
  for (const auto& l : lights) lo = std::min(lo, ElevationDeg(l)), hi = std::max(hi, ElevationDeg(l));
  std::ostringstream out;
  out.precision(3);
  out << lights.size() << " lights, elevation " << lo << " to " << hi << " deg";
  return out.str();
}

std::string DescribeModel(const fs::path& path) {
  // Read whole, so that a damaged file is reported (tests/hard_cases); the memory it needs is
  // what the renderers check before reading (cli::ReadModelWithinMemory).
  const Model m = ReadModel(path);
  std::ostringstream out;
  out << path.string() << ": model " << m.width << "x" << m.height << ", basis " << m.KindName() << " ("
      << m.Terms() << " terms), factoring " << FactoringName(m.factoring) << ", " << m.channels
      << " channel(s), value_max " << m.value_max << ", lights in " << m.light_frame << " frame"
      // Its size before any compression: what an 8-bit file holds a pixel (.ptm, .rti, the
      // compact form), four times that as floats.
      << "\n  " << m.FloatsPerPixel() + (m.factoring == Factoring::kRgb ? 0 : 3) << " values a pixel"
      << "\n  fitted in " << (m.linear_light ? "linear light (renders re-encode it)" : "the photographs' code values")
      << "; photographs encoded " << m.encoding.Name() << " (" << EscapeForMessage(m.encoding.source) << ")";
  if (m.learned) {
    out << "\n  learned: " << m.learned->planes << " PCA planes over " << m.learned->Lights()
        << " training lights, interpolated by ";
    if (m.learned->kind == "bilinear")
      out << "a bilinear " << m.learned->grid << "x" << m.learned->grid
          << " grid of the light's equidistant projection (smoothness " << m.learned->ridge << ")";
    else
      out << "a Gaussian RBF of the light angle (sigma " << m.learned->sigma << " rad, ridge "
          << m.learned->ridge << ") with an HSH-4 trend";
    out << ", lights pulled back to " << m.learned->hull_limit_rad << " rad outside their hull";
  }
  if (m.has_coverage) {
    size_t empty = 0, partial = 0;
    for (float c : m.coverage) empty += c <= 0, partial += c > 0 && c < 1;
    out << "\n  coverage: " << empty << " empty pixels (no photograph saw them), " << partial
        << " fitted on fewer than all photographs, of " << m.Pixels();
  }
  if (LowerExtension(path) == ".ptm") out << "\n  " << DescribePtm(path);
  if (LowerExtension(path) == ".rti") out << "\n  " << DescribeRti(path);
  if (LowerExtension(path) == ".json")
    out << "\n  compact 8-bit form: " << m.Terms() << " bytes per pixel before image compression, "
        << CompactModelFileBytes(path) << " bytes on disk with its images";
  out << "\n  reading it whole needs " << ((ModelReadBytes(m, path) + (1u << 20) - 1) >> 20) << " MiB";
  return out.str();
}

// "encoding: srgb (file tags: PNG sRGB chunk)", or that the tags say nothing (and why, when
// the file has tags that say nothing usable).
std::string DescribeEncodingTag(const EncodingTag& tag) {
  if (tag.encoding) return "encoding: " + tag.encoding->Name() + " (" + tag.encoding->source + ")";
  if (tag.evidence.empty()) return "encoding: the file's tags say nothing";
  return "encoding: the file's tags say nothing (" + tag.evidence + ")";
}

bool IsNativeModel(const fs::path& path) {
  try {
    Imf::InputFile file(path.c_str());
    return file.header().findTypedAttribute<Imf::StringAttribute>("ptmkit.format") != nullptr;
  } catch (const std::exception&) {
    return false;
  }
}
}  // namespace

std::string DescribeFile(const fs::path& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".ptm" || ext == ".rti" || (ext == ".exr" && IsNativeModel(path)) ||
      (ext == ".json" && IsCompactModel(path)))
    return DescribeModel(path);
  if (ext == ".lp") {
    std::vector<LpEntry> entries = ReadLp(path);
    std::vector<Eigen::Vector3d> lights;
    for (const LpEntry& e : entries) lights.push_back(e.direction);
    return path.string() + ": light positions, " + DescribeLights(lights);
  }
  if (ext == ".json") {
    Capture c = ReadCapture(path);
    std::vector<Eigen::Vector3d> lights;
    int known = 0;
    for (const CaptureImage& i : c.images)
      if (i.light_in_object || i.light_in_camera) lights.push_back(i.light_in_object ? *i.light_in_object : *i.light_in_camera), ++known;
    std::ostringstream out;
    out << path.string() << ": " << ToString(c.kind) << " capture, " << c.images.size() << " images, " << known
        << " with lights (" << DescribeLights(lights) << ")";
    if (!c.spheres.empty()) out << ", " << c.spheres.size() << " sphere hint(s)";
    return out.str();
  }
  cv::Mat image = ReadImage(path);
  std::ostringstream out;
  const char* depth = image.depth() == CV_8U ? "8-bit" : image.depth() == CV_16U ? "16-bit" : "float";
  out << path.string() << ": image " << image.cols << "x" << image.rows << ", " << image.channels()
      << " channel(s), " << depth << "\n  " << DescribeEncodingTag(ReadEncodingTag(path));
  return out.str();
}

}  // namespace ptm
