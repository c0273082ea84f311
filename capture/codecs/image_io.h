// Reading photographs whole: JPEG, PNG, TIFF and OpenEXR through the row readers
// (capture/codecs/row_reader.h: libjpeg, libpng, libtiff, OpenEXR). Colour images come back BGR.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/encoding.h"

namespace ptm {

// Decodes an image unchanged in depth (CV_8U, CV_16U or CV_32F), 1 or 3 channels (alpha is
// dropped). Throws InputError naming the file when it is missing or does not decode.
cv::Mat ReadImage(const std::filesystem::path& path);

// The file's extension in lower case, with the dot (".jpg" for "IMG_1.JPG"): how every reader
// and writer picks a format.
std::string LowerExtension(const std::filesystem::path& path);

// The value that stands for full scale in an image of this depth: 255, 65535, or 1 for float.
double FullScale(int depth);

// The most decoded bytes one byte of an OpenEXR file can hold: deflate (ZIP, ZIPS, DWA's
// lossless part) cannot exceed 1032:1, PXR24 deflates 24 of every 32 bits (1376:1), RLE 64:1,
// PIZ about 450:1 (an all-zero 18-channel float image measures 990, 1013, 1302, 63 and 405).
// EXR readers reject a header that claims more than this times the file's size (forged or
// truncated) before allocating for it.
inline constexpr double kMaxExrExpansion = 2048;

// Writes a CV_32FC1/3 image as a half- or full-float OpenEXR file, atomically.
void WriteExrImage(const std::filesystem::path& path, const cv::Mat& image, bool half = false);

// How WriteImageAtomic writes an image. The defaults write the bytes that the plain
// WriteImageAtomic (capture/base/atomic_file.h) writes.
struct ImageWriteOptions {
  int jpeg_quality = 95;  // JPEG only, clamped to 1..100.
  // Tags the file with how its values encode light, as ReadEncodingTag reads it back
  // (encoding_tags.h). PNG: an sRGB chunk for srgb, a gAMA chunk for linear (100000) or a
  // gamma G (100000 / G); JPEG: a minimal APP1 Exif with ColorSpace 1 (srgb only; it replaces
  // the JFIF header); EXR: linear only (the format says so itself: nothing is added). Other
  // pairings are refused with an InputError. Unset: no tag.
  std::optional<Encoding> encoding_tag;
};

// Writes `image` as WriteImageAtomic does, with `options`.
void WriteImageAtomic(const std::filesystem::path& target, const cv::Mat& image, const ImageWriteOptions& options);

// Checks that every image exists, decodes and has the size, channel count and depth of the
// first; throws InputError naming the first one that does not. Returns the first image's
// size and type. Decodes each image once (2 threads), reporting progress.
struct ImageSetInfo {
  cv::Size size;
  int type = 0;  // CV_8UC3, CV_16UC3, ...
};
// With `coarse`, also keeps each image as a grey copy of at most `coarse_px` on its longer
// side (CV_32F, code values normalised to 0..1, area-averaged): what the Lambertian test reads
// (capture/encoding_test.h), without a second decoding.
ImageSetInfo CheckImageSet(const std::vector<std::filesystem::path>& paths, bool quiet,
                           std::vector<cv::Mat>* coarse = nullptr, int coarse_px = 128);

// The grey copy CheckImageSet keeps.
cv::Mat CoarseGrey(const cv::Mat& image, int coarse_px);

}  // namespace ptm
