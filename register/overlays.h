// Pictures for checking registration by eye, drawn at the working scale into DIR/overlays/:
//   NNN_<stem>_checker.png  checkerboard of the reference and the registered image (tiles
//                           alternate; a misregistered image shows broken edges at tile borders),
//                           the pixels its validity mask leaves out tinted magenta
//   NNN_<stem>_diff.png     heat map of |gradient(reference) - gradient(registered)|: aligned
//                           edges cancel, a misregistered image shows doubled edges
//   NNN_<stem>_matches.png  the feature inliers, image (left) and reference (right)
//   contact_sheet.png       every checkerboard as a thumbnail with its angle, score, status
//                           (green ok, orange fallback, red failed) and valid share
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "register/register.h"

namespace ptm::reg {

// One image's overlays (BGR 8-bit, working scale).
cv::Mat DrawChecker(const RegisterResult& result, size_t image);
cv::Mat DrawDifference(const RegisterResult& result, size_t image);
cv::Mat DrawMatches(const RegisterResult& result, size_t image);
cv::Mat DrawContactSheet(const RegisterResult& result);

// Writes the files above atomically; returns how many.
int WriteOverlays(const std::filesystem::path& dir, const RegisterResult& result, bool quiet);

}  // namespace ptm::reg
