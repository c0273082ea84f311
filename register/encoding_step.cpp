// The photographs' encoding (steps.h): how their 8/16-bit values encode light. The relit model
// is Lambertian-like, in linear light, and registration in the wrong reading is 3 to 10 times
// less accurate (docs/register.md). Decided by the rule every stage follows
// (capture/encoding_choice.h): --encoding, else the files' tags, else the manifest's (unless it
// was itself assumed), else the Lambertian test (capture/encoding_test.h), which for a
// turntable capture needs the images aligned: it runs here on coarse copies sampled with the
// transforms found so far, and what it decides is recorded for the stages after.
#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "capture/base/error.h"
#include "capture/encoding_choice.h"
#include "capture/encoding_test.h"
#include "register/prepare.h"
#include "register/relit.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm::reg {
namespace {
constexpr int kCoarsePx = kLambertianTestPx;  // Longer side of the copies compared.
constexpr const char* kTestedOn = "Lambertian test on the registered coarse copies";

bool Assumed(const Encoding& e) { return e.source.rfind("assumed", 0) == 0; }

// The test on coarse copies of the working greys at the current transforms; false when some
// active image has no light (nothing to test with). Greys already decoded are encoded back.
bool TestAligned(const Work& w, LambertianTest* test) {
  const bool turntable = w.capture->kind == CaptureKind::kTurntable;
  int down = 0;
  for (int longer = std::max(w.grey.front().cols, w.grey.front().rows); longer > kCoarsePx; longer /= 2) ++down;
  const double f = 1.0 / (1 << down);
  std::vector<RelitImage> coarse(w.images.size());
  for (size_t i = 0; i < w.images.size(); ++i) {
    const CaptureImage& c = w.capture->images[i];
    RelitImage& im = coarse[i];
    im.active = w.Active(i) && (w.has_estimate[i] || static_cast<int>(i) == w.reference);
    const std::optional<Eigen::Vector3d> light =
        turntable ? c.light_in_camera : (c.light_in_object ? c.light_in_object : c.light_in_camera);
    if (im.active && !light) return false;
    if (light) im.light = *light;
    cv::Mat g = w.grey[i];  // Every image's (the samples' frame is the first's size).
    for (int k = 0; k < down; ++k) cv::pyrDown(g, g);
    im.grey = g;
    im.reference_from_image = PyramidTransform(w.transform[i], f);
  }
  cv::Mat mask = w.mask;
  for (int k = 0; k < down; ++k) cv::pyrDown(mask, mask);
  mask = mask > 127;
  SampleMatrix samples;
  std::vector<Eigen::Vector3d> lights;
  SampleCommon(coarse, mask, &samples, turntable ? &lights : nullptr);
  if (!turntable)
    for (const RelitImage& im : coarse)
      if (im.active) lights.push_back(im.light);
  if (w.greys_decoded) samples = samples.unaryExpr([&](float v) { return w.encoding.ToCode(v); });
  *test = RunLambertianTest(samples, lights);
  return true;
}
}  // namespace

void DecideEncodingBeforeReading(Work& w, int depth) {
  EncodingInputs in;
  for (const CaptureImage& im : w.capture->images) in.images.push_back(im.path);
  in.depth = depth;
  in.run_test = false;  // Here only what is stated; the test needs the images aligned.
  // A manifest whose encoding was itself assumed says nothing.
  if (w.capture->encoding && !Assumed(*w.capture->encoding)) in.stated = w.capture->encoding;
  if (w.options->encoding != "auto") {
    Encoding e;
    if (!ParseEncoding(w.options->encoding, &e)) throw UsageError("bad --encoding");
    e.source = "stated (ptm register --encoding)";
    in.forced = e;
  }
  const EncodingChoice choice = ChooseCaptureEncoding(in);
  w.encoding = choice.encoding;
  w.warnings.insert(w.warnings.end(), choice.warnings.begin(), choice.warnings.end());
  w.encoding_decided = !Assumed(choice.encoding);
  // Float photographs hold light whatever is said of them (ChooseCaptureEncoding says so).
  w.greys_decoded =
      w.encoding_decided && !w.encoding.IsLinear() && (depth == CV_8U || depth == CV_16U);
}

void ChooseEncoding(Work& w) {
  LambertianTest test;
  const bool tested = w.encoded && TestAligned(w, &test);
  // "Lambertian test on the registered coarse copies: mismatch ... on N pixels: sRGB".
  const std::string report =
      tested ? kTestedOn + test.Report().substr(std::string("Lambertian test").size()) : "";
  if (w.encoding_decided) {
    // Forced, tagged or stated: trusted unless the images contradict it, and then only a warning
    // (the test is a heuristic that a glossy object can fool).
    const bool contradicts =
        tested && test.conclusive && test.verdict.IsLinear() != w.encoding.IsLinear();
    if (contradicts)
      w.warnings.push_back("the " + report + " disagrees with the encoding taken, " +
                           w.encoding.Name() + " (" + w.encoding.source +
                           "); kept it (--encoding to choose)");
    w.encoding_report = "encoding: " + w.encoding.Name() + " (" + w.encoding.source + "); " +
                        (tested ? report : std::string("no Lambertian test"));
    return;
  }
  if (tested && test.conclusive) {
    w.encoding = test.verdict;
    w.encoding.source = report;
  } else {
    // The rule's assumption (sRGB for 8/16-bit photographs), saying why.
    const std::string assumed = w.encoding.source.substr(0, w.encoding.source.find(':'));
    w.encoding.source =
        assumed + ": the files and the manifest say nothing, and " +
        (tested ? "the " + report
                : std::string("no Lambertian test could run (an image has no light)"));
  }
  w.encoding_report =
      "encoding: " + w.encoding.Name() + " (" + w.encoding.source + "; --encoding to choose)";
  if (w.encoding.IsLinear() || !w.encoded) return;
  for (cv::Mat& grey : w.grey)
    if (!grey.empty()) grey = DecodeGrey(grey, w.encoding);
  w.greys_decoded = true;
}

}  // namespace ptm::reg
