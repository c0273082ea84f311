// The `search` step of RegisterImages (steps.h): a global start for turntable captures that needs
// no angles (angle_search.h), and with nominal angles a search inside their tolerance.
#include <cmath>
#include <cstdio>

#include "capture/base/progress.h"
#include "register/angle_search.h"
#include "register/steps.h"
#include "register/transform.h"

namespace ptm::reg {

void RunAngleSearch(Work& w) {
  const size_t n = w.images.size();
  const std::vector<CaptureImage>& in = w.capture->images;
  AngleSearchOptions so;
  so.nominal_tolerance_deg = w.options->max_nominal_gap_deg;
  std::vector<Eigen::Vector3d> lights(n, Eigen::Vector3d::UnitZ());
  std::vector<bool> active(n);
  std::vector<std::vector<cv::Mat>> chroma(n);
  bool any_nominal = false;
  so.nominal_deg.resize(n);
  for (size_t i = 0; i < n; ++i) {
    if (in[i].light_in_camera) lights[i] = *in[i].light_in_camera;
    active[i] = w.Active(i);
    // Chromaticity only for colour photographs (grey ones give the grey image again).
    if (i < w.feature_images.size() && w.feature_images[i].size() == 2) chroma[i] = w.feature_images[i];
    if (in[i].turntable_deg && w.has_estimate[i]) so.nominal_deg[i] = w.angle_deg[i], any_nominal = true;
  }
  if (!any_nominal) so.nominal_deg.clear();
  Progress progress("register: angle search", 1, w.options->quiet);
  const AngleSearchResult r = SearchAngles(w.grey, chroma, lights, active, w.reference, w.center, so);
  progress.Advance();
  w.search_report = r.report;
  w.candidates_deg.assign(n, {});
  for (size_t i = 0; i < n; ++i) {
    if (!active[i] || static_cast<int>(i) == w.reference) continue;
    for (const AngleCandidate& c : r.candidates[i]) w.candidates_deg[i].push_back(c.angle_deg);
    w.images[i].search_margin = r.margin[i];
    if (r.candidates[i].empty()) {
      w.Note(i, so.nominal_deg.empty() || !so.nominal_deg[i]
                    ? "angle search: no overlap with the reference at any angle"
                    : "angle search: nothing within --max-nominal-gap of the nominal angle");
      continue;
    }
    w.angle_deg[i] = r.candidates[i].front().angle_deg;
    w.transform[i] = TurntableReferenceFromImage(w.angle_deg[i], w.center);
    w.has_estimate[i] = true;
    w.parts[i].push_back("search");
  }
}

}  // namespace ptm::reg
