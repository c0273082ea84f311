// The viewer's interactivity on a camera-sized learned model (issue 22: "the viewer stays
// interactive on a 24 MP model"): a 6000 x 4000 model of the learned kind with 27 planes (the
// default), its GL upload, then frames drawn as `ptm view` draws them in a 1280 x 853 window
// (the model zoomed to fit, then at zoom 1 about the centre), the light dragged on a circle,
// each frame finished before the next. Prints the upload time and the median and worst frame
// times; `hsh9` as the last argument measures an HSH-9 RGB model of the same size instead (27
// floats a pixel too: the polynomial kind the learned one is compared with).
// Needs an X display: xvfb-run -a build/bin/viewer_bench [FRAMES] [PLANES] [WIDTH HEIGHT] [hsh9]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench/bench_models.h"
#include "capture/base/error.h"
#include "render/viewer.h"

namespace {
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
void Report(const char* what, const std::vector<double>& s) {
  std::printf("%-22s median %.1f ms (%.1f fps), worst %.1f ms, %zu frames\n", what,
              1e3 * Median(s), 1.0 / Median(s), 1e3 * *std::max_element(s.begin(), s.end()), s.size());
}
}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 30, planes = argc > 2 && std::atoi(argv[2]) > 0 ? std::atoi(argv[2]) : 27;
  const int width = argc > 4 && std::atoi(argv[3]) > 0 ? std::atoi(argv[3]) : 6000,
            height = argc > 4 && std::atoi(argv[4]) > 0 ? std::atoi(argv[4]) : 4000;
  const bool hsh9 = argc > 1 && std::strcmp(argv[argc - 1], "hsh9") == 0;
  ptm::Model model;
  if (hsh9) {
    ptm::bench::FillRandomModel(width, height, ptm::Basis::kHsh9, ptm::Factoring::kRgb, &model);
  } else {
    ptm::bench::FillRandomLearnedModel(width, height, planes, &model);
  }
  std::printf("model: %dx%d %s, %d floats a pixel (%.1f GB)\n", width, height,
              hsh9 ? "HSH-9 RGB" : "learned", static_cast<int>(model.FloatsPerPixel()),
              model.coeffs.size() * 4.0 / 1e9);
  try {
    ptm::ViewerState state(model.width, model.height, ptm::RenderOptions{});
    state.SetWindowSize(1280, 853);
    state.FitToWindow();
    const auto start = std::chrono::steady_clock::now();
    const std::vector<double> fit = ptm::ViewerFrameSeconds(model, state, frames);
    std::printf("window, upload and %d frames: %.1f s\n", frames + 1,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    Report("zoom to fit:", fit);
    state.ZoomAbout(0.5 * state.window_size(), 1.0 / state.zoom());
    Report("zoom 1 (centre):", ptm::ViewerFrameSeconds(model, state, frames));
  } catch (const ptm::Error& e) {
    std::fprintf(stderr, "viewer_bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
