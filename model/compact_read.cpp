// The compact form's reader (model/compact_model.h): every field, size and value checked
// before it is used, every image's length and hash before it is decoded.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "model/compact_internal.h"
#include "model/compact_model.h"
#include "model/halves.h"
#include "model/learned_json.h"

namespace ptm {
namespace fs = std::filesystem;
using namespace internal;
using nlohmann::json;

namespace {
constexpr uintmax_t kMaxJsonBytes = 64u << 20;   // The tables of 4096 lights and 64 planes fit.
constexpr long kMaxPixels = 1l << 28;            // As the native reader: 16384 x 16384.
constexpr double kMaxPlaneMagnitude = kHalfMax;  // What the writer's halves can hold.

struct Image {
  fs::path file;
  std::string format;
  std::vector<int> planes;
  uint64_t bytes = 0;
  std::string hash;
};

struct Compact {
  Model shape;
  std::vector<double> scale, bias;  // Per plane, coverage last when recorded.
  std::vector<Image> images;
};

[[noreturn]] void Bad(const std::string& src, const std::string& what) {
  throw InputError(src, "compact model: " + what);
}
const json& Field(const json& j, const char* key, const std::string& src) {
  if (!j.is_object()) Bad(src, std::string("expected an object holding '") + key + "'");
  const auto it = j.find(key);
  if (it == j.end()) Bad(src, std::string("lacks '") + key + "'");
  return *it;
}
long Integer(const json& j, const char* key, const std::string& src, long lo, long hi) {
  const json& v = Field(j, key, src);
  if (!v.is_number_integer() || v.get<long>() < lo || v.get<long>() > hi)
    Bad(src, std::string("'") + key + "' is not an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
  return v.get<long>();
}
double Number(const json& j, const char* key, const std::string& src) {
  const json& v = Field(j, key, src);
  if (!v.is_number()) Bad(src, std::string("'") + key + "' is not a number");
  return v.get<double>();
}
std::string Text(const json& j, const char* key, const std::string& src) {
  const json& v = Field(j, key, src);
  if (!v.is_string()) Bad(src, std::string("'") + key + "' is not a string");
  return v.get<std::string>();
}

json ParseJson(const fs::path& path) {
  const std::string src = path.string();
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) Bad(src, "cannot read the file");
  if (size > kMaxJsonBytes) Bad(src, "the JSON is larger than 64 MiB");
  std::ifstream in(path, std::ios::binary);
  std::string text(static_cast<size_t>(size), '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(size))) Bad(src, "cannot read the file");
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    Bad(src, "not JSON (" + EscapeForMessage(e.what()) + ")");
  }
}

Compact Parse(const fs::path& path) {
  const std::string src = path.string();
  const json j = ParseJson(path);
  if (!j.is_object() || !j.contains("format") || !j["format"].is_string() || j["format"] != kCompactFormat)
    Bad(src, std::string("not a ptmkit compact model (no \"format\": \"") + kCompactFormat + "\")");
  const long version = Integer(j, "format_version", src, 1, 1 << 30);
  if (version > kCompactFormatVersion)
    Bad(src, "format_version " + std::to_string(version) + " is not supported (this ptm reads 1.." +
                 std::to_string(kCompactFormatVersion) + ")");
  if (!j.contains("learned"))
    Bad(src, "holds no learned tables: the compact form of a polynomial model is the web viewer's "
             "(ptm publish); ptm reads the learned kinds' only (docs/formats.md)");
  const json& recon = Field(j, "reconstruction", src);
  const json& weights = Field(Field(recon, "linear", src), "weights", src);
  if (Text(weights, "function", src) != kCompactWeights || Text(recon, "combine", src) != "direct")
    Bad(src, "reconstruction is not the learned kinds' (weights function 'learned', combine 'direct')");
  Compact c;
  Model& m = c.shape;
  const long w = Integer(j, "width", src, 1, 1 << 20), h = Integer(j, "height", src, 1, 1 << 20);
  if (w * h > kMaxPixels) Bad(src, "size " + std::to_string(w) + "x" + std::to_string(h) + " is out of range");
  m.width = static_cast<int>(w), m.height = static_cast<int>(h);
  if (Integer(j, "channels", src, 1, 4) != 3) Bad(src, "a learned model has 3 channels");
  m.value_max = Number(j, "value_max", src);
  if (!(m.value_max > 0 && m.value_max < 1e30)) Bad(src, "value_max out of range");
  const json& about = Field(j, "model", src);
  const json& linear = Field(about, "linear_light", src);
  if (!linear.is_boolean()) Bad(src, "'linear_light' is not true or false");
  m.linear_light = linear.get<bool>();
  const std::string encoding = Text(about, "encoding", src);
  if (!ParseEncoding(encoding, &m.encoding)) Bad(src, "unknown encoding '" + EscapeForMessage(encoding) + "'");
  m.encoding.source = Text(about, "encoding_source", src);
  m.light_frame = Text(about, "light_frame", src);
  if (m.light_frame != "object") Bad(src, "light frame '" + EscapeForMessage(m.light_frame) + "' (only 'object')");
  m.learned = LearnedTablesFromJson(Field(j, "learned", src), src);
  if (Text(about, "kind", src) != m.learned->kind) Bad(src, "the model's kind and its tables' disagree");
  m.factoring = Factoring::kRgb, m.channels = 3;
  const int k_planes = m.learned->planes;
  const json& cover = Field(j, "coverage_plane", src);
  if (!cover.is_null() && !(cover.is_number_integer() && cover.get<long>() == k_planes))
    Bad(src, "coverage_plane must be null or " + std::to_string(k_planes) + " (after the coefficient planes)");
  m.has_coverage = !cover.is_null();
  const int total = k_planes + (m.has_coverage ? 1 : 0);
  const json& planes = Field(j, "planes", src);
  if (!planes.is_array() || static_cast<long>(planes.size()) != total)
    Bad(src, "'planes' must list " + std::to_string(total) + " planes (the tables' " + std::to_string(k_planes) +
                 (m.has_coverage ? " and coverage)" : ")"));
  for (int p = 0; p < total; ++p) {
    const std::string want = p < k_planes ? PlaneName(p) : "coverage";
    if (Text(planes[p], "name", src) != want) Bad(src, "plane " + std::to_string(p) + " must be named " + want);
    const double scale = Number(planes[p], "scale", src), bias = Number(planes[p], "bias", src);
    if (!(scale >= 0 && scale <= 2 * kMaxPlaneMagnitude && std::abs(bias) <= kMaxPlaneMagnitude))
      Bad(src, "plane " + want + "'s scale or bias is out of range");
    if (p == k_planes && (scale != 1 || bias != 0)) Bad(src, "the coverage plane's scale and bias must be 1 and 0");
    c.scale.push_back(scale), c.bias.push_back(bias);
  }
  const json& images = Field(j, "images", src);
  if (!images.is_array() || images.size() > static_cast<size_t>(total)) Bad(src, "'images' is not a list of at most one image per plane");
  std::vector<int> seen(total, 0);
  const fs::path dir = path.parent_path();
  for (const json& entry : images) {
    Image image;
    const std::string name = Text(entry, "name", src);
    image.format = Text(entry, "format", src);
    if (image.format != "png" && image.format != "jpg") Bad(src, "image format '" + EscapeForMessage(image.format) + "' (png or jpg)");
    if (!ValidImageName(name + "." + image.format))
      Bad(src, "image name '" + EscapeForMessage(name) + "' is not a file name in the model's folder");
    image.file = dir / (name + "." + image.format);
    const json& list = Field(entry, "planes", src);
    if (!list.is_array() || list.empty() || list.size() > 3) Bad(src, "an image holds 1 to 3 planes");
    for (const json& p : list) {
      if (!p.is_number_integer() || p.get<long>() < 0 || p.get<long>() >= total) Bad(src, "an image names a plane out of range");
      image.planes.push_back(static_cast<int>(p.get<long>()));
      ++seen[image.planes.back()];
    }
    if (m.has_coverage && std::count(image.planes.begin(), image.planes.end(), k_planes) &&
        (image.planes.size() != 1 || image.format != "png"))
      Bad(src, "the coverage plane travels alone in a png image");
    // No PNG or JPEG of 8-bit pixels is more than twice their raw bytes (plus headers).
    image.bytes = static_cast<uint64_t>(Integer(entry, "bytes", src, 1, 2 * w * h * 3 + (1l << 20)));
    image.hash = Text(entry, "fnv1a64", src);
    c.images.push_back(image);
  }
  for (int p = 0; p < total; ++p)
    if (seen[p] != 1) Bad(src, "plane " + std::to_string(p) + " is in " + std::to_string(seen[p]) + " images (must be 1)");
  return c;
}

// Reads one image whole, checks its length, hash, size and depth, and dequantises its planes.
void ReadImagePlanes(const Image& image, const Compact& c, Model* m) {
  const std::string src = image.file.string();
  std::error_code ec;
  if (!fs::is_regular_file(image.file, ec)) throw InputError(src, "compact model's image is missing (named by the model)");
  const uintmax_t size = fs::file_size(image.file, ec);
  if (ec || size != image.bytes)
    throw InputError(src, "compact model's image is " + std::to_string(size) + " bytes, the model says " +
                              std::to_string(image.bytes) + " (truncated or replaced)");
  std::vector<uchar> bytes(static_cast<size_t>(size));
  std::ifstream in(image.file, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
    throw InputError(src, "cannot read the compact model's image");
  if (Hex64(Fnv1a64(bytes.data(), bytes.size())) != image.hash)
    throw InputError(src, "compact model's image does not match its hash in the model (damaged or replaced)");
  bytes.clear();
  bytes.shrink_to_fit();
  const cv::Mat pixels = ReadImage(image.file);  // Names the file when it does not decode.
  const int n = static_cast<int>(image.planes.size()), want_channels = n == 1 ? 1 : 3;
  if (pixels.cols != m->width || pixels.rows != m->height || pixels.depth() != CV_8U || pixels.channels() != want_channels)
    throw InputError(src, "compact model's image is " + std::to_string(pixels.cols) + "x" + std::to_string(pixels.rows) +
                              " with " + std::to_string(pixels.channels()) + " channel(s), not " + std::to_string(m->width) +
                              "x" + std::to_string(m->height) + " 8-bit with " + std::to_string(want_channels));
  const int k_planes = m->learned->planes, step = pixels.channels();
  const size_t per_pixel = m->FloatsPerPixel();
  for (int j = 0; j < n; ++j) {
    const int p = image.planes[j], channel = n == 1 ? 0 : 2 - j;  // B, G, R in OpenCV.
    const float scale = static_cast<float>(c.scale[p] / 255.0), bias = static_cast<float>(c.bias[p]);
    cv::parallel_for_(cv::Range(0, m->height), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const uint8_t* in_row = pixels.ptr<uint8_t>(y) + channel;
        if (p == k_planes) {
          float* out = m->coverage.data() + static_cast<size_t>(y) * m->width;
          for (int x = 0; x < m->width; ++x) out[x] = in_row[x * step] / 255.0f;
        } else {
          float* out = m->CoeffsAt(y, 0) + p;
          for (int x = 0; x < m->width; ++x) out[x * per_pixel] = in_row[x * step] * scale + bias;
        }
      }
    });
  }
}
}  // namespace

bool IsCompactModel(const fs::path& path) {
  try {
    const json j = ParseJson(path);
    return j.is_object() && j.contains("format") && j["format"] == kCompactFormat;
  } catch (const std::exception&) {
    return false;
  }
}

Model ReadCompactModelShape(const fs::path& path) { return Parse(path).shape; }

Model ReadCompactModel(const fs::path& path) {
  Compact c = Parse(path);
  Model m = std::move(c.shape);
  m.Allocate();
  for (const Image& image : c.images) ReadImagePlanes(image, c, &m);
  m.Validate(path.string());
  return m;
}

uint64_t CompactModelFileBytes(const fs::path& path) {
  std::error_code ec;
  uint64_t total = fs::file_size(path, ec);
  if (ec) return 0;
  for (const Image& image : Parse(path).images) {
    const uintmax_t size = fs::file_size(image.file, ec);
    if (!ec) total += size;
  }
  return total;
}

}  // namespace ptm
