#include "publish/tiles.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <mutex>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "publish/planes.h"
#include "publish/tile_codec.h"

namespace ptm::publish {
namespace fs = std::filesystem;
namespace {

constexpr int kBins = 2560;  // Histogram of differences, 0.1 level wide, up to 256 levels.

struct Accumulator {
  std::vector<long> histogram = std::vector<long>(kBins, 0);
  double sum = 0, sum_squares = 0, max = 0;
  long samples = 0;
  void Add(double levels) {
    histogram[std::min(kBins - 1, static_cast<int>(levels * 10))]++;
    sum += levels, sum_squares += levels * levels, max = std::max(max, levels), ++samples;
  }
  void Merge(const Accumulator& o) {
    for (int i = 0; i < kBins; ++i) histogram[i] += o.histogram[i];
    sum += o.sum, sum_squares += o.sum_squares, max = std::max(max, o.max), samples += o.samples;
  }
  Fidelity Result() const {
    Fidelity f;
    f.samples = samples;
    if (samples == 0) return f;
    f.mean_levels = sum / samples, f.max_levels = max;
    long seen = 0;
    for (int i = 0; i < kBins; ++i)
      if ((seen += histogram[i]) >= 0.99 * samples) {
        f.p99_levels = (i + 1) / 10.0;
        break;
      }
    const double mse = sum_squares / samples / (255.0 * 255.0);
    f.psnr_db = mse > 0 ? 10 * std::log10(1 / mse) : 99;
    return f;
  }
};

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw InputError(path.string(), "cannot write tile (disk full?)");
}

// Compares the default render of one full-size tile's decoded planes with the float model.
// `model` and `coverage` hold the model's rows from `row0` (a band); rects are in the model.
void CheckTile(const Model& model, const uint8_t* coverage, int row0, const CompactLayout& layout,
               const std::vector<cv::Mat>& decoded, const cv::Rect& rect, const cv::Rect& core,
               int step, Accumulator* acc) {
  static const std::vector<Eigen::Vector3d> lights = CheckLights();
  std::vector<std::array<float, kMaxTerms>> weights(lights.size());
  for (size_t i = 0; i < lights.size(); ++i) EvalBasis(model.basis, lights[i], weights[i].data());
  std::vector<float> values(layout.planes.size());
  const int channels = layout.channels;
  const std::string& transfer = layout.display_transfer;
  const bool none = transfer == "none";  // The common case without a string compare per sample.
  auto display = [&](float v) {
    return none ? std::clamp(v, 0.0f, 1.0f) : DisplayTransfer(transfer, v);
  };
  for (int y = core.y; y < core.y + core.height; y += step)
    for (int x = core.x; x < core.x + core.width; x += step) {
      const size_t pixel = static_cast<size_t>(y - row0) * model.width + x;
      if (coverage && !coverage[pixel]) continue;
      for (size_t i = 0; i < decoded.size(); ++i) {
        const unsigned char* px =
            decoded[i].ptr<unsigned char>(y - rect.y) + (x - rect.x) * decoded[i].channels();
        const std::vector<int>& planes = layout.images[i].planes;
        for (size_t k = 0; k < planes.size(); ++k)
          values[planes[k]] = Dequantise(layout.planes[planes[k]], px[k]);
      }
      for (size_t l = 0; l < lights.size(); ++l) {
        float exact[3], shown[3];
        EvalPixel(model, pixel, weights[l].data(), exact);
        EvalCompactDefault(layout, values.data(), weights[l].data(), shown);
        for (int c = 0; c < channels; ++c)
          acc->Add(255.0 * std::abs(display(shown[c]) - display(exact[c])));
      }
    }
}

// How a PNG image's tiles are compressed (docs/rendering.md, measured on the 24 MP model's
// normals): a 16-bit plane's low bytes are noise, stored (zlib level 1 found nothing to take
// out of them, at 45 times the time); its high bytes and the coverage are smooth or flat,
// run-length coded after the Up filter (65% of their bytes against level 1's 71%, in half the
// time); coefficient planes at `png_level`.
struct PngCoding {
  int level = 1;
  bool runs = false;
};
std::vector<PngCoding> PngCodings(const CompactLayout& layout, const TileOptions& options) {
  std::vector<PngCoding> codings(layout.images.size(), {options.png_level, false});
  for (size_t i = 0; i < layout.images.size(); ++i) {
    const CompactImage& image = layout.images[i];
    const bool coverage = image.planes.size() == 1 && image.planes[0] == layout.coverage_plane;
    if (image.low_image >= 0 || coverage) codings[i].runs = true;
    if (image.low_image >= 0) codings[image.low_image] = {0, false};
  }
  return codings;
}

std::string Encode(const cv::Mat& tile, const std::string& format, const TileOptions& options,
                   const PngCoding& png, bool overview) {
  if (format == "png") return EncodePng(tile, png.level, png.runs);
  return EncodeJpeg(tile, overview ? std::min(options.jpeg_quality, options.overview_quality)
                                   : options.jpeg_quality);
}

}  // namespace

std::vector<Eigen::Vector3d> CheckLights() {
  std::vector<Eigen::Vector3d> lights{{0, 0, 1}};
  const double pi = std::acos(-1.0);
  const double az[4] = {30, 120, 210, 300}, el[4] = {45, 30, 60, 20};
  for (int i = 0; i < 4; ++i) {
    const double a = az[i] * pi / 180, e = el[i] * pi / 180;
    lights.emplace_back(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  }
  return lights;
}

namespace {

// Writes tiles, level by level or a band of rows at a time, and gathers what WriteTiles returns.
class TileWriter {
 public:
  TileWriter(const DziGeometry& g, const CompactLayout& layout, const fs::path& dir,
             const TileOptions& options, Progress* progress)
      : g_(g),
        layout_(layout),
        dir_(dir),
        options_(options),
        png_(PngCodings(layout, options)),
        progress_(progress) {}

  // The tiles of `level` in tile rows [row_begin, row_end), cut from `images`, which hold the
  // level's pixel rows from `image_row0`. At the full size, `band` holds the float model's
  // rows from `image_row0` (with `coverage`) and the checked tiles are compared with it.
  void WriteRows(int level, int row_begin, int row_end, const std::vector<cv::Mat>& images,
                 int image_row0, const Model* band, const uint8_t* coverage) {
    const int columns = g_.Columns(level), rows = g_.Rows(level);
    const int count = columns * (row_end - row_begin);
    cv::parallel_for_(cv::Range(0, count), [&](const cv::Range& range) {
      Accumulator acc;
      long tiles = 0;
      uint64_t bytes = 0;
      for (int t = range.start; t < range.end; ++t) {
        const int col = t % columns, row = row_begin + t / columns;
        const cv::Rect rect = g_.TileRect(level, col, row);
        const cv::Rect local = rect - cv::Point(0, image_row0);
        // The check reads half the full-size tiles, a checkerboard, once there are more than 8.
        const bool check = level == g_.MaxLevel() && (columns * rows <= 8 || (col + row) % 2 == 0);
        std::vector<cv::Mat> decoded, tiles_of = CutTiles(images, local);
        for (size_t i = 0; i < images.size(); ++i) {
          const CompactImage& image = layout_.images[i];
          const cv::Mat& tile = tiles_of[i];
          const std::string encoded =
              Encode(tile, image.format, options_, png_[i], level < g_.MaxLevel() - 1);
          WriteBytes(dir_ / (image.name + "_files") / std::to_string(level) /
                         (std::to_string(col) + "_" + std::to_string(row) + "." + image.format),
                     encoded);
          bytes += encoded.size(), ++tiles;
          if (check)
            decoded.push_back(image.format == "jpg" ? DecodeJpeg(encoded, tile.channels()) : tile);
        }
        if (check) {
          const cv::Rect core(col * g_.tile_size, row * g_.tile_size,
                              std::min(g_.tile_size, g_.width - col * g_.tile_size),
                              std::min(g_.tile_size, g_.height - row * g_.tile_size));
          CheckTile(*band, coverage, image_row0, layout_, decoded, rect, core, options_.sample_step,
                    &acc);
        }
        if (progress_) progress_->Advance(static_cast<long>(images.size()));
      }
      std::lock_guard<std::mutex> lock(mutex_);
      total_.Merge(acc);
      summary_.tiles += tiles, summary_.bytes += bytes;
    });
  }

  TileSummary Finish() {
    summary_.fidelity = total_.Result();
    return summary_;
  }

 private:
  // Each image's tile at `rect` (8-bit; a 16-bit image's high bytes here, its low bytes at
  // its low image).
  std::vector<cv::Mat> CutTiles(const std::vector<cv::Mat>& images, const cv::Rect& rect) const {
    std::vector<cv::Mat> tiles_of(images.size());
    for (size_t i = 0; i < images.size(); ++i) {
      if (images[i].empty()) continue;
      if (images[i].depth() != CV_16U) {
        tiles_of[i] = images[i](rect).clone();
        continue;
      }
      const cv::Mat wide = images[i](rect);
      cv::Mat& high = tiles_of[i];
      cv::Mat& low = tiles_of[layout_.images[i].low_image];
      high.create(wide.size(), CV_8UC(wide.channels()));
      low.create(wide.size(), CV_8UC(wide.channels()));
      for (int y = 0; y < wide.rows; ++y) {
        const uint16_t* w = wide.ptr<uint16_t>(y);
        unsigned char *h = high.ptr<unsigned char>(y), *l = low.ptr<unsigned char>(y);
        for (int k = 0; k < wide.cols * wide.channels(); ++k) h[k] = w[k] >> 8, l[k] = w[k] & 0xff;
      }
    }
    return tiles_of;
  }

  const DziGeometry& g_;
  const CompactLayout& layout_;
  const fs::path& dir_;
  const TileOptions& options_;
  const std::vector<PngCoding> png_;
  Progress* progress_;
  std::mutex mutex_;
  Accumulator total_;
  TileSummary summary_;
};

// The full size a tile row at a time: its float rows (with the overlap) read into a band,
// quantised into one set of images, tiled and checked, and its own rows halved into the next
// level, which is returned: the largest image held whole (a quarter of the full size's bytes).
// Two bands: the next one is read while this one's tiles are written (quantisation stays on
// the calling thread: OpenCV runs a parallel_for_ serially while another one is running).
std::vector<cv::Mat> WriteFullSize(ModelRows& rows, const std::vector<uint8_t>* coverage,
                                   const CompactLayout& layout, const DziGeometry& g,
                                   TileWriter* writer, TileSummary* times) {
  const int top = g.MaxLevel();
  Model bands[2];
  std::vector<uint8_t> band_coverage;
  std::vector<cv::Mat> images, half(layout.images.size());
  auto read = [&](int row) {  // (One read at a time: only it adds to seconds_read.)
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Rect rect = g.TileRect(top, 0, row);
    rows.Read(rect.y, rect.height, 1, &bands[row % 2]);
    times->seconds_read += SecondsSince(t0);
  };
  read(0);
  for (int row = 0; row < g.Rows(top); ++row) {
    const Model& band = bands[row % 2];
    const int band_y = g.TileRect(top, 0, row).y;
    const auto t0 = std::chrono::steady_clock::now();
    const uint8_t* valid = BandCoverage(band, coverage, band_y, 1, &band_coverage);
    QuantiseImages(band, valid, layout, &images);
    times->seconds_quantise += SecondsSince(t0);
    std::future<void> next;  // (Its destructor waits for it, should the tiles throw.)
    if (row + 1 < g.Rows(top)) next = std::async(std::launch::async, read, row + 1);
    writer->WriteRows(top, row, row + 1, images, band_y, &band, valid);
    const int y0 = row * g.tile_size, y1 = std::min(g.height, y0 + g.tile_size);
    for (size_t i = 0; i < images.size() && top > 0; ++i) {
      if (images[i].empty()) continue;
      if (half[i].empty()) half[i].create(g.LevelSize(top - 1), images[i].type());
      cv::Mat out = half[i].rowRange(y0 / 2, (y1 + 1) / 2);
      HalveImage(images[i].rowRange(y0 - band_y, y1 - band_y), &out);
    }
    if (next.valid()) next.get();
  }
  return half;
}

}  // namespace

TileSummary WriteTiles(ModelRows& rows, const std::vector<uint8_t>* coverage,
                       const CompactLayout& layout, const fs::path& dir, const TileOptions& options,
                       Progress* progress) {
  const Model& shape = rows.Shape();
  const DziGeometry g{shape.width, shape.height, options.tile_size, options.overlap};
  if (g.tile_size < 2 || g.tile_size % 2 != 0 || g.overlap < 0 || g.overlap >= g.tile_size)
    throw UsageError("tile size must be even (bands are halved two rows at a time), overlap less");
  for (const CompactImage& image : layout.images) {
    WriteFileAtomic(dir / (image.name + ".dzi"), DziDescriptor(g, image.format));
    for (int level = 0; level <= g.MaxLevel(); ++level)
      EnsureDirectory(dir / (image.name + "_files") / std::to_string(level));
  }
  TileWriter writer(g, layout, dir, options, progress);
  TileSummary times;
  std::vector<cv::Mat> half = WriteFullSize(rows, coverage, layout, g, &writer, &times);
  for (int level = g.MaxLevel() - 1; level >= 0; --level) {
    writer.WriteRows(level, 0, g.Rows(level), half, 0, nullptr, nullptr);
    if (level > 0)
      for (cv::Mat& image : half)
        if (!image.empty()) image = HalveImage(image);
  }
  TileSummary summary = writer.Finish();
  summary.seconds_read = times.seconds_read, summary.seconds_quantise = times.seconds_quantise;
  return summary;
}

}  // namespace ptm::publish
