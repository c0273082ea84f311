// The static surround for the validity masks (valid_masks.h): where the scene does not turn,
// found again at the final transforms over every pixel enough images see, not only those every
// image sees (relit.h's StaticRegion, which the estimation uses, looks at those only).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "register/relit.h"

namespace ptm::reg {

// Every pixel of `mask` (working size, reference frame) that at least a fifth of the active
// images (and 8) see, judged on the images that see it with the robust relit model, turned and
// unturned: static where the unturned model explains it clearly better and its unturned samples
// are lit. The pixels too few images see take the verdict of most of their judged neighbours
// (a surround's corners that the turned frames leave are static too); opened, and grown by one
// pixel. CV_8U, 255 where static.
cv::Mat StaticRegionSeen(const std::vector<RelitImage>& images, const cv::Mat& mask,
                         const RelitOptions& options);

}  // namespace ptm::reg
