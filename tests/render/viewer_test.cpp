// The viewer: its interaction maths without a window (always run), and, when an X display is
// there (DISPLAY set, e.g. under xvfb-run -a), its GL path against the CPU renderer, directly
// and through `ptm view --screenshot` versus `ptm render`.
#include "render/viewer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "model/model_io.h"
#include "render/viewer_overlay.h"
#include "render/viewer_state.h"
#include "tests/render/gl_test_models.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

constexpr double kMaxMeanLevels = 0.5;  // The GL-versus-CPU bound, 8-bit levels.
constexpr double kMaxLevels = 2.0;
constexpr double kExact = 1e-9;  // Plain double arithmetic on small integers.

glm::dvec2 Clip(const GlPlacement& p, double col, double row) {
  return {col * p.scale_x + p.offset_x, row * p.scale_y + p.offset_y};
}

TEST(ViewerState, ALargerModelIsShownWholeAndCentred) {
  ViewerState v(200, 100, RenderOptions{});
  v.SetWindowSize(100, 100);
  v.FitToWindow();
  EXPECT_NEAR(v.zoom(), 0.5, kExact);
  // Shown 100 x 50, centred: the top-left corner at window (0, 25), clip (-1, 0.5).
  const GlPlacement p = v.Placement();
  EXPECT_NEAR(Clip(p, 0, 0).x, -1.0, 1e-6);
  EXPECT_NEAR(Clip(p, 0, 0).y, 0.5, 1e-6);
  EXPECT_NEAR(Clip(p, 200, 100).x, 1.0, 1e-6);
  EXPECT_NEAR(Clip(p, 200, 100).y, -0.5, 1e-6);
}

TEST(ViewerState, ZoomKeepsThePointUnderTheCursorAndPanFollowsIt) {
  ViewerState v(64, 48, RenderOptions{});
  v.SetWindowSize(64, 48);
  v.FitToWindow();
  const glm::dvec2 cursor(10, 40);
  const glm::dvec2 before = v.WindowToModel(cursor);
  v.ZoomAbout(cursor, 3.0);
  EXPECT_NEAR(v.zoom(), 3.0, kExact);
  EXPECT_NEAR(v.WindowToModel(cursor).x, before.x, kExact);
  EXPECT_NEAR(v.WindowToModel(cursor).y, before.y, kExact);
  v.Pan(glm::dvec2(6, -3));  // The model moves with the cursor: 6 window px = 2 model px.
  EXPECT_NEAR(v.WindowToModel(cursor).x, before.x - 2, kExact);
  EXPECT_NEAR(v.WindowToModel(cursor).y, before.y + 1, kExact);
  v.ZoomAbout(cursor, 1e6);
  EXPECT_EQ(v.zoom(), ViewerState::kMaxZoom);
}

TEST(ViewerState, TheCursorPicksTheLightOnTheHemisphere) {
  ViewerState v(100, 100, RenderOptions{});
  v.SetWindowSize(200, 100);  // Disc of radius 50 about (100, 50).
  auto light = [&](double x, double y) {
    v.SetLightFromCursor(glm::dvec2(x, y));
    return v.render().light_in_object;
  };
  EXPECT_NEAR((light(100, 50) - Eigen::Vector3d(0, 0, 1)).norm(), 0, kExact);
  EXPECT_NEAR((light(150, 50) - Eigen::Vector3d(1, 0, 0)).norm(), 0, kExact);
  EXPECT_NEAR((light(100, 0) - Eigen::Vector3d(0, 1, 0)).norm(), 0, kExact);  // Window top = +y.
  EXPECT_NEAR((light(100, 75) - Eigen::Vector3d(0, -0.5, std::sqrt(0.75))).norm(), 0, kExact);
  EXPECT_NEAR((light(0, 50) - Eigen::Vector3d(-1, 0, 0)).norm(), 0, kExact);  // Outside: the rim.
  v.NudgeLight(-0.5, 0);  // Stays on the unit disc.
  EXPECT_NEAR(v.render().light_in_object.norm(), 1.0, kExact);
}

TEST(ViewerState, ModesCycleAndGainsStayInRange) {
  ViewerState v(8, 8, RenderOptions{});
  v.CycleMode();
  EXPECT_EQ(v.render().mode, RenderMode::kDiffuseGain);
  v.CycleMode(), v.CycleMode(), v.CycleMode();
  EXPECT_EQ(v.render().mode, RenderMode::kDefault);
  for (int i = 0; i < 100; ++i) v.ScaleGain(2), v.ScaleExponent(0.5);
  EXPECT_EQ(v.render().diffuse_gain, ViewerState::kMaxGain);
  EXPECT_EQ(v.render().specular_exponent, ViewerState::kMinExponent);
  v.SetMode(RenderMode::kSpecular);
  EXPECT_NE(v.Title("m.ptm").find("light (0.000, 0.000, 1.000)"), std::string::npos)
      << v.Title("m.ptm");
  EXPECT_NE(v.Title("m.ptm").find("specular"), std::string::npos);
}

bool HaveDisplay() { return std::getenv("DISPLAY") != nullptr && *std::getenv("DISPLAY") != '\0'; }

TEST(ViewerWindow, ScreenshotMatchesTheCpuInEveryMode) {
  if (!HaveDisplay()) GTEST_SKIP() << "DISPLAY is not set (run under xvfb-run -a)";
  for (const test::GlModelKind kind : {test::GlModelKind{Basis::kPtm, Factoring::kMalzbender, 3},
                                       test::GlModelKind{Basis::kHsh9, Factoring::kRgb, 3},
                                       test::GlModelKind{Basis::kHsh16, Factoring::kPlane, 3}}) {
    const Model model = test::GlTestModel(kind, 57, 43, 11);
    for (RenderMode mode : {RenderMode::kDefault, RenderMode::kDiffuseGain, RenderMode::kSpecular,
                            RenderMode::kNormals}) {
      SCOPED_TRACE(kind.Name() + " " + RenderModeName(mode));
      RenderOptions o;
      o.mode = mode;
      o.light_in_object = {0.4, -0.3, 0.7};
      const cv::Mat gpu = ViewerScreenshot(model, o);
      const cv::Mat cpu = RenderModel(model, o);
      ASSERT_EQ(gpu.size(), cpu.size());
      ASSERT_EQ(gpu.type(), cpu.type());
      const test::LevelDifference d =
          test::CompareLevels(RenderToImage(gpu, model), RenderToImage(cpu, model));
      EXPECT_LE(d.mean, kMaxMeanLevels);
      EXPECT_LE(d.max, kMaxLevels);
    }
  }
}

// A flat grey model: every pixel 0.5 under any light (PTM constant term only).
Model FlatGrey(int width, int height) {
  Model m = test::GlTestModel({Basis::kPtm, Factoring::kRgb, 1}, width, height, 1, 0.0f);
  for (size_t p = 0; p < m.Pixels(); ++p) m.coeffs[p * 6 + 5] = 0.5f;
  return m;
}

// Window frames are 8-bit: 0.5 -> 127 or 128, the background 0.15 -> 38; a level of slack.
constexpr int kWindowLevels = 2;
bool Near(const cv::Vec3b& v, int r, int g, int b) {
  return std::abs(v[0] - r) <= kWindowLevels && std::abs(v[1] - g) <= kWindowLevels &&
         std::abs(v[2] - b) <= kWindowLevels;
}

// A 400 x 200 model fitted to a 200 x 200 window: 200 x 100 in rows 50..149, its brighter
// top half (0.8 -> 204) in rows 50..99, the background above and below.
void ExpectTopUp(const cv::Mat& frame) {
  for (int col : {0, 100, 199}) {
    for (int row : {0, 48, 151, 199})
      EXPECT_TRUE(Near(frame.at<cv::Vec3b>(row, col), 38, 38, 41)) << row << "," << col;
    for (int row : {51, 75, 98})
      EXPECT_TRUE(Near(frame.at<cv::Vec3b>(row, col), 204, 204, 204)) << row << "," << col;
    for (int row : {101, 125, 148})
      EXPECT_TRUE(Near(frame.at<cv::Vec3b>(row, col), 128, 128, 128)) << row << "," << col;
  }
}

TEST(ViewerWindow, AModelLargerThanTheWindowIsShownWholeTopUp) {
  if (!HaveDisplay()) GTEST_SKIP() << "DISPLAY is not set (run under xvfb-run -a)";
  Model m = FlatGrey(400, 200);
  for (size_t p = 0; p < m.Pixels() / 2; ++p) m.coeffs[p * 6 + 5] = 0.8f;  // Top half brighter.
  ViewerState v(m.width, m.height, RenderOptions{});
  v.SetWindowSize(200, 200);
  v.FitToWindow();
  for (bool after_offscreen_pass : {false, true}) {
    SCOPED_TRACE(after_offscreen_pass ? "after an offscreen pass" : "first frame");
    const cv::Mat frame = ViewerWindowFrame(m, v, false, after_offscreen_pass);
    ASSERT_EQ(frame.size(), cv::Size(200, 200));
    ExpectTopUp(frame);
  }
}

TEST(ViewerWindow, ALinearLightModelIsShownSrgbEncodedAsRenderWritesIt) {
  if (!HaveDisplay()) GTEST_SKIP() << "DISPLAY is not set (run under xvfb-run -a)";
  Model m = FlatGrey(64, 64);
  m.linear_light = true;  // 0.5 linear is 0.7354 encoded: 188 in 8 bits.
  ViewerState v(m.width, m.height, RenderOptions{});
  v.SetWindowSize(64, 64);
  v.FitToWindow();
  const cv::Mat frame = ViewerWindowFrame(m, v, false);
  const cv::Mat written = RenderToImage(RenderModel(m, RenderOptions{}), m);
  EXPECT_TRUE(Near(frame.at<cv::Vec3b>(32, 32), 188, 188, 188)) << frame.at<cv::Vec3b>(32, 32);
  EXPECT_NEAR(written.at<uchar>(32, 32), 188, kWindowLevels);
}

TEST(ViewerWindow, TheOverlayMarksTheLightInTheBottomLeftCorner) {
  if (!HaveDisplay()) GTEST_SKIP() << "DISPLAY is not set (run under xvfb-run -a)";
  const Model m = FlatGrey(300, 300);
  RenderOptions o;
  o.light_in_object = {0.5, 0.0, std::sqrt(0.75)};
  ViewerState v(m.width, m.height, o);
  v.SetWindowSize(300, 300);
  v.FitToWindow();
  const cv::Mat frame = ViewerWindowFrame(m, v, true);
  // Widget centre: kMarginPx + kSizePx / 2 from the left and bottom; the dot half a radius right.
  const int radius = LightOverlay::DiameterFor(300, 300) / 2;
  const int centre_col = LightOverlay::kMarginPx + radius,
            centre_row = 300 - 1 - (LightOverlay::kMarginPx + radius);
  EXPECT_TRUE(Near(frame.at<cv::Vec3b>(centre_row, centre_col + radius / 2), 255, 217, 51))
      << frame.at<cv::Vec3b>(centre_row, centre_col + radius / 2);
  EXPECT_FALSE(Near(frame.at<cv::Vec3b>(centre_row, centre_col - radius / 2), 255, 217, 51));
  EXPECT_TRUE(
      Near(frame.at<cv::Vec3b>(20, 280), 128, 128, 128));  // Far from the widget: the model.
}

int RunPtm(const std::string& args, std::string* output) {
  const test::CommandResult r = test::RunCommand(std::string(PTM_BINARY) + " " + args);
  output->append(r.output);
  return r.code;
}

TEST(ViewerCommand, ScreenshotMatchesRenderOnTheCpu) {
  if (!HaveDisplay()) GTEST_SKIP() << "DISPLAY is not set (run under xvfb-run -a)";
  test::TempDir dir;
  const Model m = test::GlTestModel({Basis::kHsh9, Factoring::kRgb, 3}, 96, 72, 13);
  WriteNativeModel(dir / "model.exr", m);
  const std::string args =
      (dir / "model.exr").string() + " --light 0.5,0.3 --mode diffuse-gain --gain 3 -q ";
  std::string log;
  ASSERT_EQ(RunPtm("render " + args + "-o " + (dir / "cpu.png").string(), &log), 0) << log;
  ASSERT_EQ(RunPtm("view " + args + "--screenshot " + (dir / "view.png").string(), &log), 0) << log;
  const cv::Mat cpu = cv::imread((dir / "cpu.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat view = cv::imread((dir / "view.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(view.size(), cv::Size(m.width, m.height));  // The model's size, not the window's.
  ASSERT_EQ(view.type(), cpu.type());
  const test::LevelDifference d = test::CompareLevels(view, cpu);
  EXPECT_LE(d.mean, kMaxMeanLevels);
  EXPECT_LE(d.max, kMaxLevels);
}

TEST(ViewerCommand, HelpDescribesTheControls) {
  std::string out;
  EXPECT_EQ(RunPtm("view --help", &out), 0);
  for (const char* word :
       {"--light", "--mode", "--screenshot", "--gain", "--exponent", "wheel", "drag"})
    EXPECT_NE(out.find(word), std::string::npos) << word;
}

}  // namespace
}  // namespace ptm
