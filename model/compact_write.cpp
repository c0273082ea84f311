// The compact form's streaming writer (model/compact_model.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "model/compact_internal.h"
#include "model/compact_model.h"
#include "model/halves.h"
#include "model/learned_json.h"

namespace ptm {
namespace fs = std::filesystem;
using namespace internal;

namespace {
constexpr int kChunkRows = 64;
constexpr int kHistogramBins = 4096;
// The clamps the automatic range (clip fraction < 0) chooses among, per plane.
constexpr double kAutoClipFractions[] = {0, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3};

uint8_t CoverageByte(float v) {  // 0 stays empty; any coverage above it stays above.
  return v > 0 ? static_cast<uint8_t>(std::clamp(std::lround(255.0 * std::min(v, 1.0f)), 1l, 255l)) : 0;
}

// A name no earlier write used: 8 hex digits from the clock and the random device.
std::string Token() {
  std::random_device rd;
  const uint64_t t = static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  return Hex64((t * 0x9e3779b97f4a7c15ull) ^ (static_cast<uint64_t>(rd()) << 32) ^ rd()).substr(0, 8);
}

// The image file names an existing compact JSON at `path` refers to (none when it is absent or
// unreadable): what a new write replaces.
std::vector<std::string> ImagesNamedBy(const fs::path& path) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) > (64u << 20)) return names;
  try {
    std::ifstream in(path, std::ios::binary);
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.value("format", "") != kCompactFormat) return names;
    for (const auto& image : j.at("images")) {
      const std::string format = image.at("format").get<std::string>();
      const std::string name = image.at("name").get<std::string>() + "." + format;
      if ((format == "png" || format == "jpg") && ValidImageName(name)) names.push_back(name);
    }
  } catch (const std::exception&) {
    names.clear();
  }
  return names;
}

struct Range {
  float bias = 0, scale = 0;  // value = byte / 255 * scale + bias.
};

// Each plane's quantisation range: its min..max, with `clip` > 0 the values between its `clip`
// and 1 - `clip` quantiles, with `clip` < 0 the quantiles of least estimated error (a histogram
// of 4096 bins over min..max; the bins' outer edges).
std::vector<Range> ChooseRanges(const RawFile& scratch, const Model& shape, const std::vector<float>& lo,
                                const std::vector<float>& hi, double clip) {
  const int k_planes = shape.Terms(), w = shape.width, h = shape.height;
  std::vector<Range> ranges(k_planes);
  std::string error;
  std::mutex mutex;
  cv::parallel_for_(cv::Range(0, k_planes), [&](const cv::Range& r) {
    std::vector<uint16_t> halves(static_cast<size_t>(kChunkRows) * w);
    std::vector<float> values(halves.size());
    for (int k = r.start; k < r.end; ++k) try {
      float low = lo[k], high = hi[k];
      const double width = static_cast<double>(high) - low;
      if (clip != 0 && width > 0) {
        std::vector<uint64_t> bins(kHistogramBins, 0);
        for (int y0 = 0; y0 < h; y0 += kChunkRows) {
          const int n = std::min(kChunkRows, h - y0) * w;
          scratch.ReadAt((static_cast<uint64_t>(k) * h + y0) * w * sizeof(uint16_t), halves.data(), n * sizeof(uint16_t));
          FromHalves(halves.data(), n, values.data());
          for (int i = 0; i < n; ++i)
            ++bins[std::min(kHistogramBins - 1, static_cast<int>((values[i] - low) / width * kHistogramBins))];
        }
        // The bins [b0, b1] kept at a clip fraction: its values' share left out at each end.
        auto kept = [&](double fraction, int* b0, int* b1) {
          const double cut = fraction * static_cast<double>(w) * h;
          *b0 = 0, *b1 = kHistogramBins - 1;
          for (double s = 0; *b0 < kHistogramBins - 1 && (s += bins[*b0]) <= cut;) ++*b0;
          for (double s = 0; *b1 > *b0 && (s += bins[*b1]) <= cut;) --*b1;
        };
        int b0 = 0, b1 = kHistogramBins - 1;
        if (clip > 0) {
          kept(clip, &b0, &b1);
        } else {
          // Automatic: the clamp whose plane error is least (quantisation: step^2 / 12 for every
          // value kept; clamping: each clamped value's distance to its end, squared, at its
          // bin's centre). A colour's error is a sum over planes of that plane's error times a
          // weight squared, so the least error per plane is the least for every light.
          double best = 1e300;
          for (double fraction : kAutoClipFractions) {
            int c0 = 0, c1 = 0;
            kept(fraction, &c0, &c1);
            const double step = width * (c1 + 1 - c0) / kHistogramBins / 255, bin = width / kHistogramBins;
            double error = 0;
            for (int b = 0; b < kHistogramBins; ++b) {
              const double beyond = b < c0 ? (c0 - b - 0.5) * bin : b > c1 ? (b - c1 - 0.5) * bin : 0;
              error += bins[b] * (beyond > 0 ? beyond * beyond : step * step / 12);
            }
            if (error < best) best = error, b0 = c0, b1 = c1;
          }
        }
        low = static_cast<float>(lo[k] + width * b0 / kHistogramBins);
        high = static_cast<float>(lo[k] + width * (b1 + 1) / kHistogramBins);
        high = std::min(high, hi[k]);
      }
      ranges[k] = {low, high > low ? high - low : 0.0f};
    } catch (const InputError& e) {
      std::lock_guard lock(mutex);
      error = e.what();
    }
  });
  if (!error.empty()) throw InputError(error);
  return ranges;
}

uint8_t Quantise(float v, const Range& r, double* sq_error, uint64_t* clamped) {
  if (r.scale <= 0) {
    *sq_error += static_cast<double>(v - r.bias) * (v - r.bias);
    return 0;
  }
  const float t = (v - r.bias) / r.scale * 255.0f;
  if (t < -0.5f || t > 255.5f) ++*clamped;
  const uint8_t byte = static_cast<uint8_t>(std::clamp(std::lround(t), 0l, 255l));
  const double e = v - (byte / 255.0 * r.scale + r.bias);
  *sq_error += e * e;
  return byte;
}

// The squared error, summed over pixels, of plane `plane` as `image` (grey, 8-bit) holds it:
// what a lossy image keeps, measured on the decoded file.
double DecodedError(const RawFile& scratch, const Model& shape, int plane, const Range& range, const cv::Mat& image) {
  const int w = shape.width, h = shape.height;
  std::vector<uint16_t> halves(w);
  std::vector<float> values(w);
  double sq = 0;
  for (int y = 0; y < h; ++y) {
    scratch.ReadAt((static_cast<uint64_t>(plane) * h + y) * w * sizeof(uint16_t), halves.data(), w * sizeof(uint16_t));
    FromHalves(halves.data(), w, values.data());
    const uint8_t* row = image.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const double e = values[x] - (row[x] / 255.0 * range.scale + range.bias);
      sq += e * e;
    }
  }
  return sq;
}

// Writes one image (atomically, under a name no earlier write used) and returns its entry in
// the JSON: its planes, length and hash.
nlohmann::json WriteImage(const fs::path& dir, const std::string& name, const std::string& format,
                          const cv::Mat& image, int jpeg_quality, const std::vector<int>& planes,
                          std::vector<fs::path>* written) {
  const fs::path target = dir / (name + "." + format);
  ImageWriteOptions options;
  options.jpeg_quality = jpeg_quality;
  WriteImageAtomic(target, image, options);
  written->push_back(target);
  std::ifstream in(target, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) throw InputError(target.string(), "cannot read back the compact model's image");
  return {{"name", name}, {"format", format}, {"planes", planes}, {"bytes", bytes.size()},
          {"fnv1a64", Hex64(Fnv1a64(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size()))}};
}

// Removes the images of a write that failed before its JSON named them.
struct WrittenImages {
  std::vector<fs::path> paths;
  bool kept = false;
  ~WrittenImages() {
    std::error_code ec;
    if (!kept)
      for (const fs::path& p : paths) fs::remove(p, ec);
  }
};
}  // namespace

void CompactSink::Begin(const Model& shape) {
  if (!shape.Learned() || shape.factoring != Factoring::kRgb || shape.channels != 3)
    throw InputError("compact output", "the compact form holds the learned kinds only (fit --basis rbf or bilinear; "
                                       "polynomial models: .exr, .ptm, .rti or ptm publish)");
  if (shape.width <= 0 || shape.height <= 0) throw InputError("compact output", "model has no pixels");
  shape_ = shape;
  scratch_ = RawFile::Scratch(scratch_dir_);
  lo_.assign(shape.Terms(), std::numeric_limits<float>::max());
  hi_.assign(shape.Terms(), std::numeric_limits<float>::lowest());
  finite_ = true;
  writes_.Reset();
}

float* CompactSink::Coeffs(int row0, int rows) {
  const size_t n = static_cast<size_t>(rows) * shape_.width;
  band_row0_ = row0, band_rows_ = rows;
  writes_.StartBand(rows);
  band_.resize(n * shape_.Terms());
  band_halves_.resize(n * shape_.Terms());
  band_cover_bytes_.resize(shape_.has_coverage ? n : 0);
  return band_.data();
}

float* CompactSink::Coverage(int, int rows) {
  if (!shape_.has_coverage) return nullptr;
  band_coverage_.resize(static_cast<size_t>(rows) * shape_.width);
  return band_coverage_.data();
}

void CompactSink::CommitRow(int, int r) {
  const int w = shape_.width, planes = shape_.Terms();
  thread_local std::vector<float> values, rounded;
  values.resize(w), rounded.resize(w);
  std::vector<float> lo(planes, std::numeric_limits<float>::max()), hi(planes, std::numeric_limits<float>::lowest());
  bool ok = true;
  const float* row = band_.data() + static_cast<size_t>(r) * w * planes;
  for (int k = 0; k < planes; ++k) {
    for (int x = 0; x < w; ++x) values[x] = row[static_cast<size_t>(x) * planes + k];
    uint16_t* dst = band_halves_.data() + (static_cast<size_t>(k) * band_rows_ + r) * w;
    ToHalves(values.data(), w, dst);
    FromHalves(dst, w, rounded.data());
    for (int x = 0; x < w; ++x) {
      const float u = rounded[x];
      ok &= std::abs(u) < kHalfMax;  // NaN, Inf and half overflow fail.
      lo[k] = std::min(lo[k], u), hi[k] = std::max(hi[k], u);
    }
  }
  if (shape_.has_coverage)
    for (int x = 0; x < w; ++x) {
      const float c = band_coverage_[static_cast<size_t>(r) * w + x];
      ok &= std::isfinite(c);
      band_cover_bytes_[static_cast<size_t>(r) * w + x] = CoverageByte(c);
    }
  {
    std::lock_guard lock(mutex_);
    finite_ = finite_ && ok;
    for (int k = 0; k < planes; ++k) lo_[k] = std::min(lo_[k], lo[k]), hi_[k] = std::max(hi_[k], hi[k]);
  }
  writes_.RowCommitted([this] { WriteBand(); });
}

void CompactSink::WriteBand() {
  const size_t n = static_cast<size_t>(band_rows_) * shape_.width;
  for (int k = 0; k < shape_.Terms(); ++k)
    scratch_.WriteAt(PlaneOffset(k, band_row0_), band_halves_.data() + k * n, n * sizeof(uint16_t));
  if (shape_.has_coverage) scratch_.WriteAt(CoverageOffset(band_row0_), band_cover_bytes_.data(), n);
}

void CompactSink::Commit(int, int) { writes_.Check(); }

CompactStats CompactSink::Write(const fs::path& path, const CompactWriteOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  const std::string target = path.string();
  if (!scratch_.is_open()) throw InputError(target, "no model to write (the fit sent none)");
  if (!finite_)
    throw InputError(target, "the fitted coefficients are not finite or exceed 65504 (ill-conditioned lights?)");
  if (options.jpeg_quality < 0 || options.jpeg_quality > 100 || !(options.clip_fraction == kAutoClip || (options.clip_fraction >= 0 && options.clip_fraction < 0.1)))
    throw UsageError("compact form: JPEG quality 0..100 and a clip fraction in 0..0.1");
  const int w = shape_.width, h = shape_.height, planes = shape_.Terms();
  const std::vector<Range> ranges = ChooseRanges(scratch_, shape_, lo_, hi_, options.clip_fraction);
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  const std::string stem = path.stem().string(), token = Token();
  const bool jpeg = options.jpeg_quality > 0;
  // PNG: three planes to an image (R, G, B). JPEG: one plane to a grey image, so that neither
  // the codec's colour transform nor its chroma subsampling mixes or blurs planes.
  const int per_image = jpeg ? 1 : 3;
  CompactStats stats;
  stats.planes = planes;
  stats.plane_rms.assign(planes, 0);
  std::vector<double> sq(planes, 0);
  nlohmann::json image_list = nlohmann::json::array();
  WrittenImages written;
  std::mutex mutex;
  for (int p0 = 0; p0 < planes; p0 += per_image) {
    const int n_planes = std::min(per_image, planes - p0);
    cv::Mat image(h, w, n_planes == 1 ? CV_8UC1 : CV_8UC3, cv::Scalar::all(0));
    std::string error;
    cv::parallel_for_(cv::Range(0, (h + kChunkRows - 1) / kChunkRows), [&](const cv::Range& r) {
      std::vector<uint16_t> halves(static_cast<size_t>(kChunkRows) * w);
      std::vector<float> values(halves.size());
      std::vector<double> part(n_planes, 0);
      uint64_t clamped = 0;
      try {
        for (int chunk = r.start; chunk < r.end; ++chunk) {
          const int y0 = chunk * kChunkRows, rows = std::min(kChunkRows, h - y0), n = rows * w;
          for (int j = 0; j < n_planes; ++j) {
            scratch_.ReadAt(PlaneOffset(p0 + j, y0), halves.data(), n * sizeof(uint16_t));
            FromHalves(halves.data(), n, values.data());
            // OpenCV's channel order is B, G, R: plane j of the image goes to channel 2 - j.
            const int channel = n_planes == 1 ? 0 : 2 - j, step = image.channels();
            for (int y = 0; y < rows; ++y) {
              uint8_t* out = image.ptr<uint8_t>(y0 + y) + channel;
              for (int x = 0; x < w; ++x)
                out[x * step] = Quantise(values[y * w + x], ranges[p0 + j], &part[j], &clamped);
            }
          }
        }
      } catch (const InputError& e) {
        std::lock_guard lock(mutex);
        error = e.what();
      }
      std::lock_guard lock(mutex);
      for (int j = 0; j < n_planes; ++j) sq[p0 + j] += part[j];
      stats.clamped += clamped;
    });
    if (!error.empty()) throw InputError(error);
    std::vector<int> image_planes;
    for (int j = 0; j < n_planes; ++j) image_planes.push_back(p0 + j);
    const std::string name = stem + ".planes_" + std::to_string(image_list.size()) + "." + token;
    image_list.push_back(WriteImage(dir, name, jpeg ? "jpg" : "png", image, options.jpeg_quality, image_planes, &written.paths));
    if (jpeg) sq[p0] = DecodedError(scratch_, shape_, p0, ranges[p0], ReadImage(written.paths.back()));
  }
  nlohmann::json plane_list = nlohmann::json::array();
  for (int k = 0; k < planes; ++k) plane_list.push_back({{"name", PlaneName(k)}, {"scale", ranges[k].scale}, {"bias", ranges[k].bias}});
  if (shape_.has_coverage) {
    cv::Mat cover(h, w, CV_8UC1);
    scratch_.ReadAt(CoverageOffset(0), cover.data, static_cast<size_t>(w) * h);
    plane_list.push_back({{"name", "coverage"}, {"scale", 1.0}, {"bias", 0.0}});
    image_list.push_back(WriteImage(dir, stem + ".coverage." + token, "png", cover, 95, {planes}, &written.paths));
  }
  stats.images = static_cast<int>(image_list.size());
  stats.values = static_cast<uint64_t>(w) * h * planes;
  for (int k = 0; k < planes; ++k) stats.plane_rms[k] = std::sqrt(sq[k] / (static_cast<double>(w) * h));
  // The colour error at the training lights, assuming the planes' errors independent.
  const LearnedTables& t = *shape_.learned;
  std::vector<float> weights(t.Weights());
  double colour_sq = 0;
  for (const Eigen::Vector3d& l : t.lights) {
    t.LightWeights(l, weights.data());
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < planes; ++k)
        colour_sq += std::pow(weights[c * (planes + 1) + k + 1] * stats.plane_rms[k], 2);
  }
  stats.rms_levels_estimate = 255.0 * std::sqrt(colour_sq / (3.0 * t.Lights()));
  for (const nlohmann::json& entry : image_list) stats.file_bytes += entry["bytes"].get<uint64_t>();
  const nlohmann::json j = {
      {"format", kCompactFormat},
      {"format_version", kCompactFormatVersion},
      {"width", w},
      {"height", h},
      {"channels", 3},
      {"value_max", shape_.value_max},
      {"display_transfer", shape_.linear_light ? "srgb" : "none"},
      {"model", {{"kind", shape_.KindName()}, {"linear_light", shape_.linear_light},
                 {"encoding", shape_.encoding.Name()}, {"encoding_source", shape_.encoding.source},
                 {"light_frame", shape_.light_frame}}},
      {"planes", plane_list},
      {"images", image_list},
      {"reconstruction", {{"linear", {{"outputs", 3}, {"weights", {{"function", kCompactWeights}}}}},
                          {"combine", "direct"}}},
      {"coverage_plane", shape_.has_coverage ? nlohmann::json(planes) : nlohmann::json(nullptr)},
      {"learned", LearnedTablesToJson(t)},
      {"quantisation", {{"clip_fraction", options.clip_fraction}, {"clamped_values", stats.clamped},
                        {"values", stats.values}, {"plane_rms", stats.plane_rms},
                        {"rms_levels_estimate", stats.rms_levels_estimate}}}};
  const std::string text = j.dump(1) + "\n";
  stats.file_bytes += text.size();
  // Images first (new names, so no file of the earlier model is touched), then the JSON that
  // names them, then the images the earlier JSON named.
  const std::vector<std::string> replaced = ImagesNamedBy(path);
  WriteFileAtomic(path, text);
  written.kept = true;
  for (const std::string& old : replaced) {
    bool ours = false;
    for (const fs::path& p : written.paths) ours |= p.filename() == old;
    std::error_code ec;
    if (!ours) fs::remove(dir / old, ec);
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

nlohmann::json CompactStatsJson(const CompactStats& s, const CompactWriteOptions& o) {
  return {{"planes", s.planes}, {"images", s.images}, {"bytes_per_pixel_raw", s.planes},
          {"file_bytes", s.file_bytes}, {"image_format", o.jpeg_quality > 0 ? "jpg" : "png"},
          {"jpeg_quality", o.jpeg_quality}, {"clip_fraction", o.clip_fraction},
          {"clamped_values", s.clamped}, {"values", s.values}, {"plane_rms", s.plane_rms},
          {"quantisation_rms_levels_estimate", s.rms_levels_estimate},
          {"what", "the stored planes' colour error at the training lights, from each plane's RMS "
                   "as independent errors (8-bit levels)"}};
}

std::string DescribeCompactStats(const CompactStats& s, const CompactWriteOptions& o, double pixels) {
  char line[320];
  std::snprintf(line, sizeof(line),
                "compact form: %d planes in %d %s images, %.2f bytes per pixel on disk, ~%.2f levels "
                "RMS at the training lights from the stored planes (estimate), %llu of %llu values clamped",
                s.planes, s.images, o.jpeg_quality > 0 ? "JPEG" : "PNG", static_cast<double>(s.file_bytes) / pixels,
                s.rms_levels_estimate, static_cast<unsigned long long>(s.clamped),
                static_cast<unsigned long long>(s.values));
  return line;
}

CompactStats WriteCompactModel(const fs::path& path, const Model& model, const CompactWriteOptions& options) {
  model.Validate(path.string());
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  EnsureDirectory(dir);
  CompactSink sink(dir);
  Model shape;  // The model less its buffers.
  shape.width = model.width, shape.height = model.height, shape.basis = model.basis;
  shape.factoring = model.factoring, shape.channels = model.channels, shape.value_max = model.value_max;
  shape.linear_light = model.linear_light, shape.encoding = model.encoding;
  shape.light_frame = model.light_frame, shape.has_coverage = model.has_coverage;
  shape.learned = model.learned;
  sink.Begin(shape);
  const size_t per_row = static_cast<size_t>(model.width) * model.FloatsPerPixel();
  for (int row0 = 0; row0 < model.height; row0 += kChunkRows) {
    const int rows = std::min(kChunkRows, model.height - row0);
    std::copy_n(model.CoeffsAt(row0, 0), rows * per_row, sink.Coeffs(row0, rows));
    if (float* cover = sink.Coverage(row0, rows))
      std::copy_n(model.coverage.data() + static_cast<size_t>(row0) * model.width, static_cast<size_t>(rows) * model.width, cover);
    for (int r = 0; r < rows; ++r) sink.CommitRow(row0, r);
    sink.Commit(row0, rows);
  }
  return sink.Write(path, options);
}

}  // namespace ptm
