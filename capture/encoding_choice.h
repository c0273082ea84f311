// How a capture's encoding is decided (docs/formats.md, "Encoding"): the one rule `ptm capture`,
// `ptm fit` (given an .lp, or a manifest that states none) and `ptm register` follow.
//
//   1. A person's --encoding (`forced`) is taken. A warning says so when the files' tags or the
//      Lambertian test disagree.
//   2. Else the files' tags (capture/codecs/encoding_tags.h), when they say something. Files
//      whose tags disagree with each other are an InputError naming two of them; a stated
//      encoding (the manifest's) that the tags contradict is an InputError naming the file
//      ("--encoding to force it"). A conclusive Lambertian test that disagrees with the tags
//      gives a warning (tags are evidence; the test is a heuristic a glossy object can fool).
//   3. Else the manifest's `stated` encoding, trusted (a warning when a conclusive test
//      disagrees).
//   4. Else the Lambertian test's verdict (capture/encoding_test.h), when lights in one frame
//      are known and it is conclusive.
//   5. Else assumed: linear for float images, sRGB for 8- and 16-bit ones, and said so.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "capture/encoding.h"
#include "capture/encoding_test.h"

namespace ptm {

struct EncodingInputs {
  std::vector<std::filesystem::path> images;
  // The images as CheckImageSet's coarse greys (capture/codecs/image_io.h), when at hand; else
  // the test decodes them. Unused without lights.
  std::vector<cv::Mat> coarse;
  // One light per image, in one frame with the pixels aligned (a manual capture, or a
  // registered one); empty: the test cannot run.
  std::vector<Eigen::Vector3d> lights;
  cv::Mat valid;                  // Pixels the test may use (8-bit, the images' size); empty: all.
  std::optional<Encoding> stated;  // The manifest's.
  std::optional<Encoding> forced;  // A person's --encoding.
  bool run_test = true;           // False where nothing downstream depends on the answer.
  int depth = CV_8U;              // The images' depth (float images are linear unless told).
};

struct EncodingChoice {
  Encoding encoding;                    // Its source says which step decided, and why.
  std::vector<std::string> warnings;    // Disagreements that did not stop the choice.
  std::optional<LambertianTest> test;   // When it ran.
};

EncodingChoice ChooseCaptureEncoding(const EncodingInputs& inputs);

// Whether two encodings name the same transfer, gammas within 0.01 (Adobe RGB's 563/256 is
// "gamma 2.2").
bool SameTransferWithin(const Encoding& a, const Encoding& b);

}  // namespace ptm
