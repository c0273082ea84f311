// The first view and the relighting rate of a published site in headless Chromium (software
// WebGL2: SwiftShader), served from 127.0.0.1 by the tests' static server:
//   publish_view_bench SITE [WIDTH HEIGHT] [REPEAT]
// Prints, per round (a fresh browser each time, so nothing is cached): the milliseconds from
// navigation to window.ptmkit.ready (every tile of the fitted view drawn), the bytes and
// requests the server answered; then frames per second of relighting (a new light every
// frame, the GPU waited for) at zoom fit and zoom 1, in the default and specular modes.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/publish/browser_harness.h"

using ptm::test::Browser;
using ptm::test::StaticServer;

namespace {

constexpr const char* kWaitReady = R"(const done = arguments[arguments.length - 1];
  window.ptmkit.ready.then((i) => done({ok: true, info: i,
      now: performance.now()}),
    (e) => done({ok: false, error: String(e)}));)";

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: publish_view_bench SITE [WIDTH HEIGHT] [REPEAT]\n");
    return 1;
  }
  const int width = argc > 3 ? std::atoi(argv[2]) : 1280,
            height = argc > 3 ? std::atoi(argv[3]) : 800;
  const int repeat = argc > 4 ? std::atoi(argv[4]) : 3;
  if (ptm::test::ChromiumPath().empty() || ptm::test::ChromedriverPath().empty()) {
    std::fprintf(
        stderr,
        "publish_view_bench: needs chromium and chromium-driver (scripts/install-deps.sh)\n");
    return 2;
  }
  StaticServer server(argv[1]);
  std::vector<double> ms, mb;
  for (int r = 0; r < repeat; ++r) {
    Browser browser(width, height);
    server.ResetCounts();
    browser.Navigate(server.Url("index.html"));
    const nlohmann::json ready = browser.ExecuteAsync(kWaitReady);
    if (!ready["ok"].get<bool>()) {
      std::fprintf(stderr, "publish_view_bench: the page failed: %s\n", ready.dump().c_str());
      return 3;
    }
    // The viewer's performance.now() at ready counts from the navigation's start.
    const double page_ms = ready["info"]["ms"].get<double>();
    ms.push_back(page_ms);
    mb.push_back(server.bytes_served() / 1e6);
    std::printf(
        "first view %d: drawn %.0f ms after the navigation started (script ran at %.0f ms), %.2f "
        "MB in %ld requests "
        "(%d tiles at level %d), %dx%d\n",
        r + 1, page_ms, ready["now"].get<double>(), server.bytes_served() / 1e6, server.requests(),
        ready["info"]["tiles"].get<int>(), ready["info"]["level"].get<int>(), width, height);
    const nlohmann::json& marks = ready["info"]["marks"];
    std::printf(
        "  viewer made %.0f ms, program built %.0f, first tile %.0f, last tile %.0f, drawn %.0f\n",
        marks.value("start", 0.0), marks.value("program", 0.0), marks.value("firstTile", 0.0),
        marks.value("lastTile", 0.0), marks.value("ready", 0.0));
    if (r + 1 < repeat) continue;
    for (const char* view : {"", "?zoom=1", "?mode=specular", "?zoom=1&mode=specular"}) {
      browser.Navigate(server.Url(std::string("index.html") + view));
      browser.ExecuteAsync(kWaitReady);
      const nlohmann::json fps = browser.ExecuteAsync(
          "const done = arguments[arguments.length - 1]; "
          "window.ptmkit.viewer.benchmark(30).then(done);");
      std::printf("relighting %-24s %.1f fps (%.0f ms a frame, %dx%d canvas, SwiftShader)\n",
                  view[0] ? view : "(zoom fit, default)", fps["fps"].get<double>(),
                  fps["ms_per_frame"].get<double>(), fps["width"].get<int>(),
                  fps["height"].get<int>());
    }
  }
  std::printf("first view: median %.0f ms (target < 3000), %.2f MB (target < 15)\n", Median(ms),
              Median(mb));
  return 0;
}
