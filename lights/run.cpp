// RunLights: the stage from a manifest on disk to its output folder.
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/lp.h"
#include "capture/manifest.h"
#include "lights/lights.h"
#include "lights/lights_io.h"
#include "lights/overlays.h"

namespace ptm {

LightsSummary RunLights(const std::filesystem::path& capture_path,
                        const std::filesystem::path& out_dir, const LightsOptions& options,
                        LightsResult* result_out) {
  options.Check();
  const Capture capture = ReadCapture(capture_path);
  LightsResult result;
  try {
    result = FindLights(capture, options);
  } catch (const InputError& e) {  // FindLights sees a Capture, not the file: name it here.
    throw InputError(capture_path.string(), e.what());
  } catch (const NumericalError& e) {
    throw NumericalError(capture_path.string() + ": " + e.what());
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> dropped;
  const Capture with_lights = CaptureWithLights(WithoutImages(capture, options.drop), result,
                                                options.keep_flagged, &dropped);
  LightsSummary& s = result.summary;
  s.written = static_cast<int>(with_lights.images.size());
  if (!dropped.empty()) {
    std::string list;
    for (size_t i = 0; i < dropped.size() && i < 12; ++i) list += (i ? ", " : "") + dropped[i];
    if (dropped.size() > 12) list += ", ...";
    s.warnings.push_back(
        std::to_string(dropped.size()) + " image(s) left out of capture.json and lights.lp" +
        (options.keep_flagged ? ""
                              : " (--keep-flagged keeps shadowed, ambiguous and suspect ones)") +
        ": " + list);
  }
  bool any_direction = false;
  for (const ImageLight& im : result.images) any_direction |= im.has_direction;
  if (!any_direction)
    throw InputError(capture_path.string(),
                     "no image has a clear highlight; nothing to write (see the warnings)");
  EnsureDirectory(out_dir);
  // With every light flagged there is no manifest to write (it needs an image); lights.json
  // and the overlays still say why, and the exit code below says not to trust them.
  if (!with_lights.images.empty()) {
    WriteLp(out_dir / "lights.lp", LpEntries(with_lights, out_dir));
    WriteCapture(out_dir / "capture.json", with_lights);
  }
  if (options.overlays) lights::WriteOverlays(out_dir / "overlays", result, options.quiet);
  s.seconds_write = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.seconds_total += s.seconds_write;
  // Last, so a lights.json on disk means the other files are complete.
  WriteFileAtomic(out_dir / "lights.json",
                  LightsJson(result, capture, capture_path, out_dir, options).dump(2) + "\n");
  const LightsSummary summary = s;
  if (result_out) *result_out = std::move(result);
  // Estimates exist but too few pass their checks: the files are there to look at (overlays/,
  // lights.json), and the exit code says they are not to be trusted.
  if (summary.ok < options.min_ok_fraction * summary.images || summary.written == 0) {
    char line[200];
    std::snprintf(line, sizeof(line),
                  "only %d of %d images have a light that passed every check (%d suspect, %d "
                  "shadowed, %d ambiguous, %d without a highlight; --min-ok-fraction %.2f); see ",
                  summary.ok, summary.images, summary.suspect, summary.shadowed, summary.ambiguous,
                  summary.no_highlight, options.min_ok_fraction);
    throw NumericalError(capture_path.string() + ": " + line + (out_dir / "overlays").string() +
                         " and the warnings above");
  }
  return summary;
}

}  // namespace ptm
