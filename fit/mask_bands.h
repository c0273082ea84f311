// Validity masks (capture/valid_mask.h) read band by band beside the photographs
// (fit/band_stream.h), one decoder per distinct mask file (a capture's one mask is read once for
// all its images).
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "fit/band_stream.h"

namespace ptm {

class MaskBands {
 public:
  // masks[i]: image i's mask ("" for none); `size` the photographs'. Throws InputError naming a
  // mask that is not an image or whose size is not the photographs'.
  MaskBands(const std::vector<std::filesystem::path>& masks, cv::Size size, int band_rows);
  int count() const { return static_cast<int>(distinct_.size()); }  // Distinct mask files.
  void Begin();
  void End();
  // Decodes the next `rows` rows of distinct mask u into `slot` (0 = invalid, 255 = valid).
  // Thread-safe across masks.
  void Read(int u, int rows, int slot);
  // Row r of the band in `slot` of image i's mask; null when image i has none (all valid).
  const uint8_t* Row(int i, int slot, int r) const {
    return of_[i] < 0 ? nullptr : valid_[slot][of_[i]].ptr<uint8_t>(r);
  }

 private:
  std::vector<std::filesystem::path> distinct_;
  std::vector<int> of_;  // Per image, its distinct mask (-1: none).
  std::unique_ptr<BandStream> stream_;
  std::vector<cv::Mat> valid_[2];
};

}  // namespace ptm
