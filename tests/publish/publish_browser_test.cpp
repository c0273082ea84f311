// The published site in a real browser: headless Chromium (Debian's chromium and
// chromium-driver, SwiftShader's WebGL2) opens it from a static server on 127.0.0.1, takes the
// light and mode from the URL, waits for window.ptmkit.ready and is screenshotted; the
// screenshot is compared with `ptm render` of the same float model at zoom 1, 1/2 and 1/4, for
// every model kind. Bad URL parameters, a browser without WebGL2 and file:// show messages.
// Skips when chromium or chromedriver is absent (scripts/install-deps.sh installs them).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "model/model_io.h"
#include "publish/site.h"
#include "tests/publish/browser_harness.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// The viewer's bounds against `ptm render` (the issue's): 8-bit levels over the model's pixels.
constexpr double kMeanBound = 2.0;
constexpr double kP99Bound = 6.0;

#define SKIP_WITHOUT_CHROMIUM()                                         \
  if (test::ChromiumPath().empty() || test::ChromedriverPath().empty()) \
  GTEST_SKIP() << "chromium or chromedriver not installed (scripts/install-deps.sh installs them)"

std::string Ptm(const std::string& args) { return std::string(PTM_BINARY) + " " + args + " 2>&1"; }

// 400 x 300 (2 x 2 tiles at full size), a relief with coloured regions, 30 lights.
constexpr const char* kScene = R"({"format":"ptmkit-scene","format_version":1,
  "image":{"width":400,"height":300},"seed":3,
  "surface":{"height_scale":1.5,"features":[
    {"type":"bump","center_px":[120,110],"sigma_px":30,"height_px":20},
    {"type":"bump","center_px":[290,190],"sigma_px":40,"height_px":-16},
    {"type":"ridge","points_px":[[40,260],[360,230]],"sigma_px":6,"height_px":5}]},
  "albedo":{"color":[0.6,0.55,0.5],"regions":[
    {"shape":"disc","center_px":[300,80],"radius_px":60,"color":[0.8,0.3,0.2]},
    {"shape":"rect","min_px":[20,150],"max_px":[160,290],"color":[0.2,0.45,0.75]}]},
  "lights":{"type":"spiral","count":30,"min_elevation_deg":15,"max_elevation_deg":80}})";

struct Fixture {
  test::TempDir dir;
  fs::path capture;
};

Fixture& Shared() {
  static Fixture* f = [] {
    auto* fx = new Fixture;
    std::ofstream(fx->dir / "scene.json") << kScene;
    const auto r = test::RunCommand(Ptm("simulate " + (fx->dir / "scene.json").string() + " -o " +
                                        (fx->dir / "cap").string() + " --quiet"));
    EXPECT_EQ(r.code, 0) << r.output;
    fx->capture = fx->dir / "cap" / "capture.json";
    return fx;
  }();
  return *f;
}

fs::path Fit(const std::string& name, const std::string& args) {
  const fs::path out = Shared().dir / name;
  if (!fs::exists(out)) {
    const auto r = test::RunCommand(
        Ptm("fit " + Shared().capture.string() + " -o " + out.string() + " " + args + " --quiet"));
    EXPECT_EQ(r.code, 0) << r.output;
  }
  return out;
}

// `ptm render` as 8-bit BGR (16-bit renders rounded to 8 bits).
cv::Mat Render(const fs::path& model, const std::string& light, const std::string& mode) {
  const fs::path png = Shared().dir / "expected.png";
  const auto r = test::RunCommand(Ptm("render " + model.string() + " --light " + light +
                                      " --mode " + mode + " -o " + png.string() + " --quiet"));
  EXPECT_EQ(r.code, 0) << r.output;
  cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED), out;
  image.convertTo(out, CV_32F, image.depth() == CV_16U ? 255.0 / 65535.0 : 1.0);
  if (out.channels() == 1) cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  return out;  // Float, 8-bit levels: area averaging for zoom 1/2 happens before rounding.
}

struct Difference {
  double mean = 0, p99 = 0;
};

// Over the pixels `valid` marks (CV_8U, nonzero), every channel.
Difference Compare(const cv::Mat& shown, const cv::Mat& expected, const cv::Mat& valid) {
  std::vector<double> d;
  for (int y = 0; y < shown.rows; ++y)
    for (int x = 0; x < shown.cols; ++x) {
      if (!valid.at<unsigned char>(y, x)) continue;
      for (int c = 0; c < 3; ++c)
        d.push_back(
            std::abs(shown.at<cv::Vec3b>(y, x)[c] - std::round(expected.at<cv::Vec3f>(y, x)[c])));
    }
  Difference out;
  if (d.empty()) return out;
  for (double v : d) out.mean += v;
  out.mean /= d.size();
  std::nth_element(d.begin(), d.begin() + static_cast<long>(0.99 * (d.size() - 1)), d.end());
  out.p99 = d[static_cast<size_t>(0.99 * (d.size() - 1))];
  return out;
}

constexpr const char* kWaitReady = R"(const done = arguments[arguments.length - 1];
  window.ptmkit.ready.then((info) => done({ok: true, info, errors: window.ptmkit.errors,
      origin: window.ptmkit.viewer.modelToScreen(0, 0), zoom: window.ptmkit.viewer.state.zoom}),
    (e) => done({ok: false, error: String(e && e.message || e)}));)";

class Session {
 public:
  explicit Session(const fs::path& site) : server_(site), browser_(800, 600) {}
  json Open(const std::string& query) {
    browser_.Navigate(server_.Url("index.html" + query));
    return browser_.ExecuteAsync(kWaitReady);
  }
  // The model's rectangle on screen at `zoom`, from the viewer's own placement.
  cv::Mat Shown(const json& ready, cv::Size size) {
    const cv::Mat canvas = browser_.ElementScreenshot("canvas.ptmkit-gl");
    const int x = static_cast<int>(std::lround(ready["origin"][0].get<double>()));
    const int y = static_cast<int>(std::lround(ready["origin"][1].get<double>()));
    EXPECT_TRUE(x >= 0 && y >= 0 && x + size.width <= canvas.cols && y + size.height <= canvas.rows)
        << "model at " << x << "," << y << " of a " << canvas.cols << "x" << canvas.rows
        << " canvas";
    return canvas(cv::Rect(x, y, size.width, size.height)).clone();
  }
  test::Browser& browser() { return browser_; }
  test::StaticServer& server() { return server_; }

 private:
  test::StaticServer server_;
  test::Browser browser_;
};

struct Case {
  std::string name;
  fs::path model;
  bool coverage = false;
};

void CheckKind(const Case& k, const std::vector<std::string>& modes) {
  SCOPED_TRACE(k.name);
  const fs::path site = Shared().dir / ("site_" + k.name);
  const Model model = ReadModel(k.model);
  std::vector<uint8_t> coverage(model.Pixels(), 1);
  cv::Mat valid(model.height, model.width, CV_8U, cv::Scalar(255));
  if (k.coverage) {  // A hand-marked empty disc and the left strip (issue 21's coverage).
    for (int y = 0; y < model.height; ++y)
      for (int x = 0; x < model.width; ++x)
        if (x < 40 || std::hypot(x - 200, y - 150) < 50)
          coverage[y * model.width + x] = 0, valid.at<uchar>(y, x) = 0;
  }
  publish::PublishOptions o;
  o.quiet = true;
  o.force = true;
  o.title = k.name;
  if (k.coverage) o.coverage = &coverage;
  publish::PublishModel(model, k.model.string(), site, o);
  Session session(site);
  const std::string light = "0.35,-0.25";
  for (const std::string& mode : modes) {
    for (const double zoom : {1.0, 0.5, 0.25}) {  // The full size, its half, an overview level.
      if (zoom != 1.0 && mode != "default" && mode != "diffuse-gain") continue;
      if (zoom == 0.25 && mode != "default") continue;
      SCOPED_TRACE(mode + " at zoom " + std::to_string(zoom));
      const json ready =
          session.Open("?light=" + light + "&mode=" + mode + "&zoom=" + std::to_string(zoom));
      ASSERT_TRUE(ready["ok"].get<bool>()) << ready.dump();
      EXPECT_TRUE(ready["errors"].empty()) << ready.dump();
      const cv::Size size(static_cast<int>(model.width * zoom),
                          static_cast<int>(model.height * zoom));
      const cv::Mat shown = session.Shown(ready, size);
      cv::Mat expected = Render(k.model, light, mode), mask = valid;
      if (zoom != 1.0) {
        cv::resize(expected, expected, size, 0, 0, cv::INTER_AREA);
        cv::resize(valid, mask, size, 0, 0, cv::INTER_AREA);
        mask = mask == 255;  // Only pixels whose sources are all valid.
      }
      const Difference d = Compare(shown, expected, mask);
      if (const char* dump = std::getenv("PTM_PUBLISH_TEST_DUMP")) {  // For a person to look at.
        std::string stem(dump);
        stem.append("/").append(k.name).append("_").append(mode).append("_").append(
            std::to_string(zoom));
        cv::imwrite(stem + "_browser.png", shown);
        cv::imwrite(stem + "_render.png", expected);
      }
      EXPECT_LE(d.mean, kMeanBound);
      EXPECT_LE(d.p99, kP99Bound);
      std::printf("  %-16s %-13s zoom %.2f: mean %.2f levels, p99 %.1f\n", k.name.c_str(),
                  mode.c_str(), zoom, d.mean, d.p99);
      if (k.coverage && zoom == 1.0) {  // Empty pixels are transparent: the page shows through.
        int wrong = 0;
        for (int y = 0; y < shown.rows; ++y)
          for (int x = 0; x < shown.cols; ++x)
            if (!coverage[y * model.width + x] &&
                cv::norm(shown.at<cv::Vec3b>(y, x), cv::Vec3b(41, 38, 38), cv::NORM_INF) > 1)
              ++wrong;
        EXPECT_EQ(wrong, 0) << "empty pixels not showing the background";
      }
    }
  }
}

TEST(Viewer, MatchesRenderForEveryModelKindAndZoom) {
  SKIP_WITHOUT_CHROMIUM();
  const std::vector<std::string> all = {"default", "diffuse-gain", "specular", "normals"};
  const fs::path hsh9 = Fit("hsh9_rgb.exr", "--basis hsh9 --factoring rgb");
  // Grey: the colour fit's channels averaged, a grey model of real coefficients.
  const fs::path grey = Shared().dir / "hsh9_grey.exr";
  {
    const Model colour = ReadModel(hsh9);
    Model g = colour;
    g.channels = 1;
    g.Allocate();
    const int t = colour.Terms();
    for (size_t p = 0; p < colour.Pixels(); ++p)
      for (int k = 0; k < t; ++k)
        g.coeffs[p * t + k] = (colour.coeffs[p * 3 * t + k] + colour.coeffs[p * 3 * t + t + k] +
                               colour.coeffs[p * 3 * t + 2 * t + k]) /
                              3;
    WriteNativeModel(grey, g);
  }
  const std::vector<Case> cases = {
      {"ptm_rgb", Fit("ptm_rgb.ptm", "--format rgb")},
      {"ptm_lrgb", Fit("ptm_lrgb.ptm", "--format lrgb")},
      {"hsh4_rgb", Fit("hsh4_rgb.exr", "--basis hsh4 --factoring rgb")},
      {"hsh9_rgb", hsh9},
      {"hsh16_rgb", Fit("hsh16_rgb.exr", "--basis hsh16 --factoring rgb")},
      {"hsh9_malzbender", Fit("hsh9_malzbender.exr", "--basis hsh9 --factoring malzbender")},
      {"ptm_length", Fit("ptm_length.exr", "--basis ptm --factoring length")},
      {"hsh9_plane", Fit("hsh9_plane.exr", "--basis hsh9 --factoring plane")},
      {"hsh9_grey", grey},
      {"hsh9_linear", Fit("hsh9_linear.exr", "--basis hsh9 --linear")},
      {"hsh9_coverage", hsh9, true},
      {"hsh9_rti", Fit("hsh9.rti", "--basis hsh9")},
  };
  const char* only = std::getenv("PTM_PUBLISH_TEST_KINDS");  // e.g. "hsh9_rgb,ptm_lrgb"
  auto wanted = [&](const std::string& name) {
    if (!only) return true;
    std::string list(1, ',');
    list.append(only).append(1, ',');
    return list.find(std::string(1, ',').append(name).append(1, ',')) != std::string::npos;
  };
  for (const Case& k : cases)
    if (wanted(k.name))
      CheckKind(k, k.name == "hsh9_rgb" || k.name == "ptm_lrgb" || k.name == "hsh9_plane" ||
                           k.name == "hsh9_malzbender" || k.name == "hsh9_grey" ||
                           k.name == "hsh9_linear"
                       ? all
                       : std::vector<std::string>{"default"});
}

TEST(Viewer, BadUrlParametersShowAMessageAndTheModelStillShows) {
  SKIP_WITHOUT_CHROMIUM();
  const fs::path site = Shared().dir / "site_bad_url";
  const auto r = test::RunCommand(Ptm("publish " +
                                      Fit("hsh4_rgb.exr", "--basis hsh4 --factoring rgb").string() +
                                      " -o " + site.string() + " --force --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  Session session(site);
  const json ready = session.Open("?light=2,3&mode=shiny&zoom=abc&colour=red");
  ASSERT_TRUE(ready["ok"].get<bool>()) << ready.dump();
  EXPECT_EQ(ready["errors"].size(), 4u) << ready.dump();
  const json text = session.browser().Execute(
      "const m = document.querySelector('.ptmkit-message'); return m && m.offsetParent !== null ? "
      "m.textContent : null;");
  ASSERT_TRUE(text.is_string()) << "no visible message";
  for (const char* part : {"light=2,3", "mode=shiny", "zoom=abc", "colour"})
    EXPECT_NE(text.get<std::string>().find(part), std::string::npos) << text;
  // Not a blank canvas: the model is drawn with the defaults.
  const cv::Mat shown =
      session.Shown(ready, cv::Size(static_cast<int>(400 * ready["zoom"].get<double>()) - 1,
                                    static_cast<int>(300 * ready["zoom"].get<double>()) - 1));
  cv::Scalar mean, spread;
  cv::meanStdDev(shown, mean, spread);
  EXPECT_GT(spread[0], 5.0) << "the view is blank";
}

// Mouse, touch-like pointers, wheel and keys as a person uses them (events dispatched in the
// page), the URL following the view, the help overlay, and the script embedding.
TEST(Viewer, InputMovesTheLightZoomsAndTheUrlFollows) {
  SKIP_WITHOUT_CHROMIUM();
  const fs::path site = Shared().dir / "site_input";
  const auto r = test::RunCommand(Ptm("publish " +
                                      Fit("hsh4_rgb.exr", "--basis hsh4 --factoring rgb").string() +
                                      " -o " + site.string() + " --force --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  std::ofstream(site / "embed.html")
      << R"(<!DOCTYPE html><html><head><link rel="stylesheet" href="ptmkit-viewer.css">
<script src="ptmkit-gl.js"></script><script src="ptmkit-viewer.js"></script></head>
<body><p>A collection record.</p><div id="rti" style="width:320px;height:240px"></div>
<script>window.embedded = ptmkit.mount(document.getElementById('rti'), {base: ''});</script></body></html>)";
  Session session(site);
  ASSERT_TRUE(session.Open("?light=0,0")["ok"].get<bool>());
  const json after = session.browser().ExecuteAsync(R"(const done = arguments[arguments.length - 1];
    const v = window.ptmkit.viewer, e = v.element, b = v.canvas.getBoundingClientRect();
    const at = (x, y) => ({clientX: b.left + x, clientY: b.top + y, pointerId: 1, button: 0, bubbles: true});
    // Drag from the centre to three quarters of the way to the right edge of the inscribed disc.
    const r = Math.min(b.width, b.height) / 2;
    e.dispatchEvent(new PointerEvent('pointerdown', at(b.width / 2, b.height / 2)));
    e.dispatchEvent(new PointerEvent('pointermove', at(b.width / 2 + 0.75 * r, b.height / 2)));
    e.dispatchEvent(new PointerEvent('pointerup', at(b.width / 2 + 0.75 * r, b.height / 2)));
    const light = v.state.light.slice();
    e.dispatchEvent(new KeyboardEvent('keydown', {key: '3', bubbles: true}));
    const mode = v.state.mode;
    e.dispatchEvent(new KeyboardEvent('keydown', {key: 'ArrowUp', bubbles: true}));
    const zoom0 = v.state.zoom;
    e.dispatchEvent(new WheelEvent('wheel', {clientX: b.left + 10, clientY: b.top + 10, deltaY: -100, bubbles: true, cancelable: true}));
    const zoom1 = v.state.zoom, corner = v.screenToModel(10, 10);
    e.dispatchEvent(new KeyboardEvent('keydown', {key: '?', bubbles: true}));
    const help = e.querySelector('.ptmkit-help');
    setTimeout(() => v.whenIdle().then(() => done({light, mode, after: v.state.light, zoom0, zoom1, corner,
      help: help && !help.hidden, url: location.search})), 400);)");
  EXPECT_NEAR(after["light"][0].get<double>(), 0.75, 0.01) << after.dump();
  EXPECT_NEAR(after["light"][1].get<double>(), 0.0, 0.01);
  EXPECT_NEAR(after["light"][2].get<double>(), std::sqrt(1 - 0.75 * 0.75), 0.01);
  EXPECT_EQ(after["mode"], "specular");
  EXPECT_NEAR(after["after"][1].get<double>() - after["light"][1].get<double>(), 0.05, 1e-6)
      << "arrow up: lv + 0.05";
  EXPECT_NEAR(after["zoom1"].get<double>() / after["zoom0"].get<double>(), 1.2, 1e-6)
      << "one wheel notch";
  EXPECT_TRUE(after["help"].get<bool>()) << "? shows the help";
  const std::string url = after["url"];
  EXPECT_NE(url.find("mode=specular"), std::string::npos) << url;
  double lu = 0, lv = 0;
  ASSERT_EQ(std::sscanf(url.c_str() + url.find("light=") + 6, "%lf,%lf", &lu, &lv), 2) << url;
  EXPECT_NEAR(lu, after["after"][0].get<double>(), 6e-4) << url;  // Three decimals.
  EXPECT_NEAR(lv, after["after"][1].get<double>(), 6e-4) << url;
  EXPECT_NE(url.find("zoom="), std::string::npos) << url;
  EXPECT_EQ(url.find("zoom=fit"), std::string::npos) << "zoomed: no longer fitted " << url;
  EXPECT_NE(url.find("center="), std::string::npos) << url;
  // The URL it wrote opens the same view.
  const json again = session.Open(url);
  ASSERT_TRUE(again["ok"].get<bool>()) << again.dump();
  EXPECT_TRUE(again["errors"].empty()) << again.dump();
  EXPECT_NEAR(again["zoom"].get<double>(), after["zoom1"].get<double>(), 1e-3);
  // Mounted by a script in another page's element.
  session.browser().Navigate(session.server().Url("embed.html"));
  const json embedded =
      session.browser().ExecuteAsync(R"(const done = arguments[arguments.length - 1];
    window.embedded.ready.then((i) => done({ok: true, tiles: i.tiles, w: window.embedded.canvas.width}),
      (e) => done({ok: false, error: String(e)}));)");
  ASSERT_TRUE(embedded["ok"].get<bool>()) << embedded.dump();
  EXPECT_EQ(embedded["w"].get<int>(), 320);
  EXPECT_GT(embedded["tiles"].get<int>(), 0);
}

TEST(Viewer, WithoutWebGl2OrFromFileTheViewerSaysWhy) {
  SKIP_WITHOUT_CHROMIUM();
  const fs::path site = Shared().dir / "site_messages";
  const auto r = test::RunCommand(Ptm("publish " +
                                      Fit("hsh4_rgb.exr", "--basis hsh4 --factoring rgb").string() +
                                      " -o " + site.string() + " --force --quiet"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string read_message =
      "const m = document.querySelector('.ptmkit-message'); return m ? m.textContent : null;";
  {
    test::StaticServer server(site);
    test::Browser browser(640, 480, {"--disable-3d-apis"});
    browser.Navigate(server.Url("index.html"));
    const json ready = browser.ExecuteAsync(kWaitReady);
    EXPECT_FALSE(ready["ok"].get<bool>());
    const json text = browser.Execute(read_message);
    ASSERT_TRUE(text.is_string());
    EXPECT_NE(text.get<std::string>().find("WebGL2"), std::string::npos) << text;
  }
  test::Browser browser(640, 480);
  browser.Navigate("file://" + fs::absolute(site / "index.html").string());
  const json ready = browser.ExecuteAsync(kWaitReady);
  EXPECT_FALSE(ready["ok"].get<bool>()) << "Chromium refuses file:// fetches: README.txt says so";
  const json text = browser.Execute(read_message);
  ASSERT_TRUE(text.is_string());
  EXPECT_NE(text.get<std::string>().find("Serve the folder"), std::string::npos) << text;
}

}  // namespace
}  // namespace ptm
