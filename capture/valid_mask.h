// Validity masks (docs/formats.md, "Capture manifest"): where each photograph saw the object.
// Register writes one per image (the pixels resampled from inside the camera's frame, outside a
// static surround); a person gives one to `ptm capture --mask`. Not register's --mask (an
// object mask in the reference frame). Every stage that reads photographs leaves the invalid
// pixels out.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace ptm {

// Reads a validity mask: any image whose non-zero pixels are valid (a colour image's any
// channel), returned as CV_8U 255 / 0 of `size`. Throws InputError naming the file when it is
// not an image, is not of `size`, or leaves no valid pixel.
cv::Mat ReadValidMask(const std::filesystem::path& path, cv::Size size);

}  // namespace ptm
