#include "apps/fit_input.h"

#include <cstdio>
#include <opencv2/core.hpp>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "capture/encoding_choice.h"
#include "capture/lp.h"
#include "capture/manifest.h"

namespace ptm {

FitInput LoadFitInput(const std::filesystem::path& input, const std::filesystem::path& images_dir) {
  FitInput in;
  if (LowerExtension(input) == ".lp") {
    for (const LpEntry& e : ReadLp(input)) {
      std::filesystem::path p = ResolveLpImage(e.name, input.parent_path(), images_dir);
      if (p.empty())
        throw InputError(input.string(), "image '" + e.name + "' not found (looked beside the .lp" +
                                             std::string(images_dir.empty() ? "" : " and in " + images_dir.string()) +
                                             "; give --images DIR)");
      in.images.push_back(p);
      in.lights_in_object.push_back(e.direction);
    }
    return in;
  }
  Capture capture = ReadCapture(input);
  in.lights_in_object = capture.LightsInObject(input.string());
  if (capture.HasLightPositions()) in.positions_in_object = capture.LightPositionsInObject(input.string());
  for (const CaptureImage& image : capture.images) in.images.push_back(image.path);
  for (const CaptureImage& image : capture.images)
    if (image.light_power) in.powers.push_back(*image.light_power);
  if (!in.powers.empty() && in.powers.size() != capture.images.size())
    throw InputError(input.string(), "\"light_power\" is given for " + std::to_string(in.powers.size()) + " of " +
                                         std::to_string(capture.images.size()) + " images: give it for all or none");
  in.encoding = capture.encoding;
  if (capture.HasValidMasks())
    for (size_t i = 0; i < capture.images.size(); ++i) in.valid_masks.push_back(capture.ValidMaskOf(i));
  // Spheres are where the camera saw them: in a registered turntable capture they have moved.
  if (capture.kind == CaptureKind::kManual)
    for (const SphereHint& s : capture.spheres) in.spheres.emplace_back(s.center_px.x(), s.center_px.y(), s.radius_px);
  return in;
}

Encoding ChooseEncoding(const FitInput& input, const std::string& forced, int depth, bool matters) {
  EncodingInputs in;
  in.images = input.images;
  in.lights = input.lights_in_object;
  in.depth = depth;
  in.run_test = matters;
  // A manifest whose encoding was itself assumed says nothing: the fit may know better.
  if (input.encoding && input.encoding->source.rfind("assumed", 0) != 0) in.stated = input.encoding;
  if (!forced.empty()) {
    Encoding e;
    if (!ParseEncoding(forced, &e)) throw UsageError("--encoding must be srgb, linear or 'gamma G', not '" + forced + "'");
    e.source = "stated (--encoding)";
    in.forced = e;
  }
  const EncodingChoice choice = ChooseCaptureEncoding(in);
  for (const std::string& w : choice.warnings) std::fprintf(stderr, "fit: warning: %s\n", w.c_str());
  return choice.encoding;
}

}  // namespace ptm
