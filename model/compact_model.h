// The compact 8-bit form of a learned model (docs/formats.md, "Compact learned model"):
// `NAME.json` (`ptmkit-compact`, version 1) beside its images `NAME.planes_I.TOKEN.png`, each
// holding three of the K coefficient planes in its R, G and B as bytes,
//   value = byte / 255 * scale + bias   (per plane, from the plane's range),
// plus a grey `NAME.coverage.TOKEN.png` where the model records coverage. K bytes per pixel
// before image compression (27 for the default K = 27, as HSH-9 in RGB).
//
// CompactSink takes a streamed fit as PtmSink does: the coefficients go to an unlinked scratch
// file as half floats (plane by plane, 2K bytes per pixel on disk, one band in memory) while
// each plane's range is tracked; Write chooses the scales and biases, quantises one image at a
// time and writes every file atomically: the images first, under names no earlier write used
// (TOKEN), then the JSON, which names them; then the images the replaced JSON named are removed.
// An interrupted write leaves the earlier model whole (and at worst unreferenced images). The
// JSON records each image's length and FNV-1a hash, so a damaged or swapped image is refused.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "capture/base/raw_file.h"
#include "model/fit_sink.h"

namespace ptm {

inline constexpr double kAutoClip = -1;  // clip_fraction: chosen per plane (below).

struct CompactWriteOptions {
  // Share of each plane's values left out at each end of its range (clamped when quantised,
  // and counted); 0 is the plane's min..max. kAutoClip (the default): per plane, the share
  // among 0..1e-3 whose estimated squared error (quantisation plus clamping) is least. A fixed
  // 1e-4 measured better than min..max on every capture and scene of bench/compact_cost.sh
  // (by 0.001-0.021 dB), 1e-3 and above worse.
  double clip_fraction = kAutoClip;
  int jpeg_quality = 0;  // 0: lossless PNG images; 1..100: JPEG at that quality (lossy).
};

// What Write measured, for the fit's report.
struct CompactStats {
  int planes = 0, images = 0;
  uint64_t values = 0, clamped = 0;  // Coefficients quantised, and those clamped to a range's end.
  // RMS error of each plane (model units) as stored: 8-bit rounding and clamping, and for
  // JPEG planes what the decoded image loses.
  std::vector<double> plane_rms;
  // RMS colour error the stored planes add at the training lights, in 8-bit levels of the full
  // scale, estimated from plane_rms as independent errors: sqrt(mean_l,c sum_k w_ck(l)^2 e_k^2).
  double rms_levels_estimate = 0;
  uint64_t file_bytes = 0;  // The JSON and its images.
  double seconds = 0;
};

class CompactSink : public FitSink {
 public:
  explicit CompactSink(std::filesystem::path scratch_dir = std::filesystem::temp_directory_path())
      : scratch_dir_(std::move(scratch_dir)) {}
  // Throws InputError when the shape is not a learned kind (the form holds those only).
  void Begin(const Model& shape) override;
  float* Coeffs(int row0, int rows) override;
  float* Chroma(int, int) override { return nullptr; }
  float* Coverage(int row0, int rows) override;
  void CommitRow(int row0, int r) override;
  void Commit(int row0, int rows) override;  // Reports a failed scratch write.
  // Writes the JSON at `path` and its images beside it. Throws InputError naming the file when
  // a coefficient is not finite or a write fails.
  CompactStats Write(const std::filesystem::path& path, const CompactWriteOptions& options) const;

 private:
  void WriteBand();
  uint64_t PlaneOffset(int plane, int row) const {
    return (static_cast<uint64_t>(plane) * shape_.height + row) * shape_.width * sizeof(uint16_t);
  }
  uint64_t CoverageOffset(int row) const {
    return PlaneOffset(shape_.Terms(), 0) + static_cast<uint64_t>(row) * shape_.width;
  }

  std::filesystem::path scratch_dir_;
  Model shape_;
  int band_row0_ = 0, band_rows_ = 0;
  BandWrites writes_;
  std::vector<float> band_, band_coverage_;  // The band being finished, Model layout.
  std::vector<uint16_t> band_halves_;        // Its halves, [plane][band row][x].
  std::vector<uint8_t> band_cover_bytes_;    // Its coverage bytes, [band row][x].
  RawFile scratch_;  // [plane][row][x] halves, then [row][x] coverage bytes.
  std::vector<float> lo_, hi_;  // Each plane's range, of the values as stored (halves).
  bool finite_ = true;
  std::mutex mutex_;
};

// The fit report's `compact` object (docs/formats.md), and its one-line summary.
nlohmann::json CompactStatsJson(const CompactStats& stats, const CompactWriteOptions& options);
std::string DescribeCompactStats(const CompactStats& stats, const CompactWriteOptions& options, double pixels);

// Writes a learned model in memory through a CompactSink (the scratch file beside `path`).
CompactStats WriteCompactModel(const std::filesystem::path& path, const Model& model,
                               const CompactWriteOptions& options);

// Whether `path` is a JSON file naming the format `ptmkit-compact` (cheap: reads the JSON only).
bool IsCompactModel(const std::filesystem::path& path);
// The learned Model of a compact form, dequantised, or only its shape (JSON checked, images not
// read). Throws InputError naming the JSON or the image for anything malformed: not JSON,
// another format or a newer version, missing or mistyped fields, sizes out of range, tables
// that disagree, a missing, short, damaged or mis-sized image.
Model ReadCompactModel(const std::filesystem::path& path);
Model ReadCompactModelShape(const std::filesystem::path& path);
// The bytes on disk: the JSON and every image it names (0 for an image that is absent).
uint64_t CompactModelFileBytes(const std::filesystem::path& path);

}  // namespace ptm
