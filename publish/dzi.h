// The Deep Zoom (DZI) pyramid geometry: level L (the largest) is the image, each level below
// half the one above (rounded up) down to 1x1 at level 0; each level is cut into tiles of
// tile_size pixels, each extended by `overlap` pixels into its neighbours, as Deep Zoom
// readers (OpenSeadragon, OpenLIME) expect: NAME.dzi beside NAME_files/LEVEL/COL_ROW.FORMAT.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace ptm::publish {

struct DziGeometry {
  int width = 0, height = 0;  // Of the largest level.
  int tile_size = 254;        // Tile core; with the overlap a tile is at most 256 pixels.
  int overlap = 1;

  int MaxLevel() const;                 // ceil(log2(max(width, height))).
  cv::Size LevelSize(int level) const;  // ceil(size / 2^(MaxLevel - level)).
  int Columns(int level) const;
  int Rows(int level) const;
  cv::Rect TileRect(int level, int col, int row) const;  // With the overlap, clipped.
  long TileCount() const;                                // Tiles of every level.
};

// The NAME.dzi XML descriptor.
std::string DziDescriptor(const DziGeometry& geometry, const std::string& format);

// The next level down: each pixel the mean of the (up to) 2x2 pixels above it, rounded
// (CV_8U or CV_16U).
cv::Mat HalveImage(const cv::Mat& image);
// The same into `out`, allocated by the caller ((rows + 1) / 2 by (cols + 1) / 2, the type of
// `image`; a region of a larger image).
void HalveImage(const cv::Mat& image, cv::Mat* out);

}  // namespace ptm::publish
