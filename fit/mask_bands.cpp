#include "fit/mask_bands.h"

#include <algorithm>

#include "capture/codecs/row_reader.h"

namespace ptm {

MaskBands::MaskBands(const std::vector<std::filesystem::path>& masks, cv::Size size,
                     int band_rows) {
  for (const std::filesystem::path& m : masks) {
    if (m.empty()) {
      of_.push_back(-1);
      continue;
    }
    const auto it = std::find(distinct_.begin(), distinct_.end(), m);
    of_.push_back(static_cast<int>(it - distinct_.begin()));
    if (it == distinct_.end()) distinct_.push_back(m);
  }
  if (distinct_.empty()) return;
  // Every mask must be of one type (the first's); BandStream checks the size of each.
  const int type = OpenRowReader(distinct_[0])->type();
  stream_ = std::make_unique<BandStream>(distinct_, size, type, band_rows);
  for (std::vector<cv::Mat>& slot : valid_) {
    slot.resize(distinct_.size());
    for (cv::Mat& m : slot) m.create(band_rows, size.width, CV_8U);
  }
}

void MaskBands::Begin() {
  if (stream_) stream_->Begin();
}

void MaskBands::End() {
  if (stream_) stream_->End();
}

void MaskBands::Read(int u, int rows, int slot) {
  stream_->ReadImage(u, rows, slot);
  const cv::Mat band = stream_->band(u, slot).rowRange(0, rows);
  cv::Mat& valid = valid_[slot][u];
  valid.setTo(0);
  for (int c = 0; c < band.channels(); ++c) {  // Any channel's non-zero value is valid.
    cv::Mat plane;
    cv::extractChannel(band, plane, c);
    valid.rowRange(0, rows).setTo(255, plane != 0);
  }
}

}  // namespace ptm
