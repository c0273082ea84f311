// Every image of a capture read band by band in lockstep: the fit holds a few rows of each
// photograph, never a whole one, and decodes the images of a band on all cores. Two slots of
// band buffers let the next band decode while the current one is used (fitter.cpp).
//
// A pass that must see every image before the fit can start (the basis selection's sampling)
// can record the decoded bands (RecordImage) in an unlinked scratch file; the passes after it
// then replay them from there instead of decoding the photographs again. The decoded capture
// (width x height x channels x images: 2.9 GB for 40 6000x4000 8-bit photographs) goes through
// the page cache, not the process's memory; replaying costs a read of it, where decoding costs
// the entropy decoding of every JPEG again (most of the time at these sizes).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <opencv2/core.hpp>
#include <vector>

#include "capture/base/raw_file.h"
#include "capture/codecs/row_reader.h"

namespace ptm {

class BandStream {
 public:
  // `size` and `type` are what every image must have (the first image's).
  BandStream(const std::vector<std::filesystem::path>& paths, cv::Size size, int type, int band_rows);
  // (Re)opens every image at its first row. Throws InputError naming a file that is missing,
  // not an image, or differs in size or type from the first.
  void Begin();
  // Decodes the next `count` rows of image i into band(i, slot) rows 0..count-1. Thread-safe
  // across images. Throws InputError naming the file.
  void ReadImage(int i, int count, int slot);
  // A reader of image i alone at its first row, checked as Begin checks it.
  std::unique_ptr<RowReader> Open(int i) const;
  // Starts a recording in an unlinked scratch file in `dir`. Throws InputError naming `dir`
  // when the file cannot be created.
  void StartRecording(const std::filesystem::path& dir);
  // Decodes image i whole, band by band, calling visit(row0, band) for each band (rows
  // 0..rows-1 of `band` valid) and recording it. Thread-safe across images; one decoder and
  // one band at a time. Throws InputError naming the file; a failed scratch write (a full
  // disk) only ends the recording.
  void RecordImage(int i, const std::function<void(int row0, int rows, const cv::Mat& band)>& visit);
  // Once every image was recorded: from the next Begin on, bands are read from the recording.
  // Returns false, with the reason, when the recording failed (the images are decoded again).
  bool FinishRecording(std::string* reason);
  // Closes the readers (their decoders' memory) until the next Begin().
  void End();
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
  uint64_t RecordOffset(int i, int row0) const;  // Of image i's band at row0 in the recording.

  std::vector<std::unique_ptr<RowReader>> readers_;
  std::vector<cv::Mat> bands_[2];  // Two slots of one band per image.
  RawFile recording_;              // [band][image][band row][x][channel] samples.
  std::mutex record_mutex_;
  std::string record_error_;
  bool replay_ = false;            // Bands come from the recording.
  std::vector<int> next_row_;      // Per image, when replaying.
};

}  // namespace ptm
