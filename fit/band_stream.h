// Every image of a capture read band by band in lockstep: the fit holds a few rows of each
// photograph, never a whole one, and decodes the images of a band on all cores. Two slots of
// band buffers let the next band decode while the current one is used (fitter.cpp).
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "capture/codecs/row_reader.h"

namespace ptm {

class BandStream {
 public:
  // `size` and `type` are what every image must have (the first image's).
  BandStream(const std::vector<std::filesystem::path>& paths, cv::Size size, int type, int band_rows);
  // (Re)opens every image at its first row. Throws InputError naming a file that is missing,
  // not an image, or differs in size or type from the first.
  void Begin();
  // Decodes the next `count` rows of every image into bands()[i] rows 0..count-1.
  void Read(int count);
  // Decodes the next `count` rows of image i into band(i, slot) rows 0..count-1. Thread-safe
  // across images. Throws InputError naming the file.
  void ReadImage(int i, int count, int slot);
  // A reader of image i alone at its first row, checked as Begin checks it (for passes that
  // read the images one at a time).
  std::unique_ptr<RowReader> Open(int i) const;
  // Closes the readers (their decoders' memory) until the next Begin().
  void End();
  const std::vector<cv::Mat>& bands() const { return bands_[0]; }
  const cv::Mat& band(int i, int slot) const { return bands_[slot][i]; }
  int band_rows() const { return band_rows_; }
  int width() const { return size_.width; }
  int height() const { return size_.height; }
  size_t size() const { return paths_->size(); }

 private:
  const std::vector<std::filesystem::path>* paths_;
  cv::Size size_;
  int type_;
  int band_rows_;
  std::vector<std::unique_ptr<RowReader>> readers_;
  std::vector<cv::Mat> bands_[2];  // Two slots of one band per image.
};

}  // namespace ptm
