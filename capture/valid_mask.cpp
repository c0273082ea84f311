#include "capture/valid_mask.h"

#include <string>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"

namespace ptm {

cv::Mat ReadValidMask(const std::filesystem::path& path, cv::Size size) {
  const cv::Mat image = ReadImage(path);  // InputError naming the file when it does not decode.
  if (image.size() != size)
    throw InputError(path.string(), "validity mask is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                        ", the images are " + std::to_string(size.width) + "x" +
                                        std::to_string(size.height));
  cv::Mat valid(size, CV_8U, cv::Scalar(0));
  for (int c = 0; c < image.channels(); ++c) {
    cv::Mat plane;
    cv::extractChannel(image, plane, c);
    valid.setTo(255, plane != 0);
  }
  if (cv::countNonZero(valid) == 0) throw InputError(path.string(), "validity mask leaves no valid pixel");
  return valid;
}

}  // namespace ptm
