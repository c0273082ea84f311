#include "publish/dzi.h"

#include <algorithm>

namespace ptm::publish {

int DziGeometry::MaxLevel() const {
  int level = 0;
  while ((1L << level) < std::max(width, height)) ++level;
  return level;
}

cv::Size DziGeometry::LevelSize(int level) const {
  const long divisor = 1L << (MaxLevel() - level);
  return {static_cast<int>((width + divisor - 1) / divisor),
          static_cast<int>((height + divisor - 1) / divisor)};
}

int DziGeometry::Columns(int level) const {
  return (LevelSize(level).width + tile_size - 1) / tile_size;
}
int DziGeometry::Rows(int level) const {
  return (LevelSize(level).height + tile_size - 1) / tile_size;
}

cv::Rect DziGeometry::TileRect(int level, int col, int row) const {
  const cv::Size size = LevelSize(level);
  const int x0 = std::max(0, col * tile_size - overlap),
            y0 = std::max(0, row * tile_size - overlap);
  const int x1 = std::min(size.width, (col + 1) * tile_size + overlap);
  const int y1 = std::min(size.height, (row + 1) * tile_size + overlap);
  return {x0, y0, x1 - x0, y1 - y0};
}

long DziGeometry::TileCount() const {
  long count = 0;
  for (int l = 0; l <= MaxLevel(); ++l) count += static_cast<long>(Columns(l)) * Rows(l);
  return count;
}

std::string DziDescriptor(const DziGeometry& g, const std::string& format) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<Image xmlns=\"http://schemas.microsoft.com/deepzoom/2008\" Format=\"" +
         format + "\" Overlap=\"" + std::to_string(g.overlap) + "\" TileSize=\"" +
         std::to_string(g.tile_size) + "\">\n  <Size Width=\"" + std::to_string(g.width) +
         "\" Height=\"" + std::to_string(g.height) + "\"/>\n</Image>\n";
}

namespace {
template <typename T>
void Halve(const cv::Mat& image, cv::Mat* out) {
  const int channels = image.channels();
  cv::parallel_for_(cv::Range(0, out->rows), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const T* a = image.ptr<T>(2 * r);
      const T* b = image.ptr<T>(std::min(2 * r + 1, image.rows - 1));
      const int nr = 2 * r + 1 < image.rows ? 2 : 1;
      T* dst = out->ptr<T>(r);
      int c = 0;
      if (nr == 2)  // Whole 2x2 blocks (all but an odd last column), without the edge's tests.
        for (; c < image.cols / 2; ++c)
          for (int k = 0; k < channels; ++k) {
            const int i = 2 * c * channels + k;
            dst[c * channels + k] =
                static_cast<T>((a[i] + a[i + channels] + b[i] + b[i + channels] + 2) / 4);
          }
      for (; c < out->cols; ++c) {
        const int x0 = 2 * c, x1 = std::min(2 * c + 1, image.cols - 1);
        const int n = nr * (x1 > x0 ? 2 : 1);
        for (int k = 0; k < channels; ++k) {
          int sum = a[x0 * channels + k] + (x1 > x0 ? a[x1 * channels + k] : 0);
          if (nr == 2) sum += b[x0 * channels + k] + (x1 > x0 ? b[x1 * channels + k] : 0);
          dst[c * channels + k] = static_cast<T>((sum + n / 2) / n);
        }
      }
    }
  });
}
}  // namespace

cv::Mat HalveImage(const cv::Mat& image) {
  cv::Mat out((image.rows + 1) / 2, (image.cols + 1) / 2, image.type());
  HalveImage(image, &out);
  return out;
}

void HalveImage(const cv::Mat& image, cv::Mat* out) {
  CV_Assert(image.depth() == CV_8U || image.depth() == CV_16U);
  CV_Assert(out->type() == image.type() && out->rows == (image.rows + 1) / 2 &&
            out->cols == (image.cols + 1) / 2);
  if (image.depth() == CV_8U)
    Halve<unsigned char>(image, out);
  else
    Halve<uint16_t>(image, out);
}

}  // namespace ptm::publish
