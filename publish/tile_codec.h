// Tile images in memory: JPEG through libjpeg(-turbo) and PNG through libpng. JPEG tiles hold
// independent planes, so they are written as RGB without the YCbCr transform (the Adobe
// marker says so; browsers and libjpeg decode them as RGB) and without chroma subsampling,
// every component with the same quantisation table.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace ptm::publish {

// `tile`: CV_8UC1 or CV_8UC3 (R, G, B order, not OpenCV's BGR). Throws InputError on failure.
std::string EncodeJpeg(const cv::Mat& tile, int quality);
// `runs`: zlib's run-length strategy (no string matching) instead of its default; level 0
// stores the rows (what noise, such as a 16-bit plane's low bytes, compresses to anyway).
std::string EncodePng(const cv::Mat& tile, int compression_level, bool runs = false);
// Decodes what EncodeJpeg wrote (R, G, B order); `channels` 1 or 3. Throws InputError.
cv::Mat DecodeJpeg(const std::string& bytes, int channels);

}  // namespace ptm::publish
