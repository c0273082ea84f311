// The GL renderer against the CPU reference: every basis, factoring and mode, within 0.5 mean
// and 2 max 8-bit levels; the readback layout (top row first, grey stays grey); reuse of the
// uploaded model across lights; the texture limits; and `ptm render --gpu` end to end.
// Needs EGL (Mesa's surfaceless platform): skips with the reason when no context can be made.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "fit/fitter.h"
#include "model/model_io.h"
#include "render/gl_renderer.h"
#include "tests/render/gl_test_models.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

// The bound: GL and CPU differ by float rounding only, so after 8-bit quantisation at
// most a level here and there (a value on a rounding boundary), never a visible shift.
constexpr double kMaxMeanLevels = 0.5;
constexpr double kMaxLevels = 2.0;
// Float renders before quantisation: sums of up to 16 O(1) products in a different order
// (and with fused multiply-adds) differ by a few float ulps.
constexpr float kFloatTolerance = 2e-5f;

class GlRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      context_ = std::make_unique<EglContext>();
    } catch (const Error& e) {
      skip_reason_ = e.what();
    }
  }
  static void TearDownTestSuite() { context_.reset(); }
  void SetUp() override {
    if (!context_) GTEST_SKIP() << "no EGL context: " << skip_reason_;
    context_->MakeCurrent();
  }
  static std::unique_ptr<EglContext> context_;
  static std::string skip_reason_;
};
std::unique_ptr<EglContext> GlRender::context_;
std::string GlRender::skip_reason_;

std::vector<test::GlModelKind> AllKinds() {
  std::vector<test::GlModelKind> kinds;
  for (Basis b : {Basis::kPtm, Basis::kHsh4, Basis::kHsh9, Basis::kHsh16}) {
    kinds.push_back({b, Factoring::kRgb, 1});
    for (Factoring f :
         {Factoring::kRgb, Factoring::kMalzbender, Factoring::kLength, Factoring::kPlane})
      kinds.push_back({b, f, 3});
  }
  return kinds;
}

const RenderMode kModes[] = {RenderMode::kDefault, RenderMode::kDiffuseGain, RenderMode::kSpecular,
                             RenderMode::kNormals};
// Overhead, oblique, grazing (below the HSH clamp of theta), and from below the horizon.
const Eigen::Vector3d kLights[] = {
    {0, 0, 1}, {-0.3, 0.5, 0.8}, {0.7, -0.6, 0.15}, {0.2, 0.1, -0.3}};

TEST_F(GlRender, MatchesTheCpuForEveryModelKindAndMode) {
  unsigned seed = 1;
  for (const test::GlModelKind& kind : AllKinds()) {
    const Model model = test::GlTestModel(kind, 61, 47, seed++);  // Odd sizes: no alignment luck.
    GlRenderer gl(model);
    for (RenderMode mode : kModes)
      for (const Eigen::Vector3d& light : kLights) {
        SCOPED_TRACE(kind.Name() + " " + RenderModeName(mode) + " light " +
                     std::to_string(light.x()) + "," + std::to_string(light.y()) + "," +
                     std::to_string(light.z()));
        RenderOptions o;
        o.mode = mode;
        o.light_in_object = light;
        o.diffuse_gain = 2.5;
        o.specular_exponent = 40;
        const cv::Mat cpu = RenderModel(model, o);
        cv::Mat gpu;
        gl.Render(o, &gpu);
        ASSERT_EQ(gpu.size(), cpu.size());
        ASSERT_EQ(gpu.type(), cpu.type());
        const test::LevelDifference d =
            test::CompareLevels(RenderToImage(gpu, model), RenderToImage(cpu, model));
        EXPECT_LE(d.mean, kMaxMeanLevels);
        EXPECT_LE(d.max, kMaxLevels);
        if (mode == RenderMode::kDefault || mode == RenderMode::kNormals) {
          EXPECT_LE(cv::norm(gpu, cpu, cv::NORM_INF), kFloatTolerance);
        }
      }
  }
}

// Learned models (rbf and bilinear, K = 27, fitted to a shiny 40-light scene): the same weights
// of the light as uniforms, the same sum per pixel; within 1 level everywhere (the issue's
// bound), in every mode (derived modes through the tables' luminance PTM), at lights inside,
// beyond and below the training lights' hull.
TEST_F(GlRender, LearnedModelsMatchTheCpuWithinALevel) {
  test::TempDir dir;
  const auto lights = test::HemisphereLights(40, 15, 85);
  const auto images = test::WriteImages(dir.path(), 37, 29, lights, [](int r, int c, const Eigen::Vector3d& l, float* rgb) {
    const Eigen::Vector3d n = Eigen::Vector3d(0.4 * std::sin(0.3 * c), 0.3 * std::cos(0.25 * r), 1).normalized();
    const double spec = 0.3 * std::pow(std::max(0.0, n.dot((l + Eigen::Vector3d(0, 0, 1)).normalized())), 30);
    for (int k = 0; k < 3; ++k) rgb[k] = static_cast<float>(std::min(1.0, (0.3 + 0.2 * k) * std::max(0.0, n.dot(l)) + spec));
  }, ".png");
  for (const char* kind : {"rbf", "bilinear"}) {
    FitOptions fo;
    fo.basis = kind;
    fo.quiet = true;
    Model model;
    FitModel(images, lights, fo, &model);
    ASSERT_TRUE(model.Learned());
    ASSERT_EQ(model.KindName(), kind);
    GlRenderer gl(model);
    for (RenderMode mode : kModes)
      for (const Eigen::Vector3d& light : kLights) {
        SCOPED_TRACE(std::string(kind) + " " + RenderModeName(mode) + " light " + std::to_string(light.x()) + "," +
                     std::to_string(light.y()));
        RenderOptions o;
        o.mode = mode;
        o.light_in_object = light;
        const cv::Mat cpu = RenderModel(model, o);
        cv::Mat gpu;
        gl.Render(o, &gpu);
        const test::LevelDifference d = test::CompareLevels(RenderToImage(gpu, model), RenderToImage(cpu, model));
        EXPECT_LE(d.max, 1.0);
      }
  }
}

// Whatever the fit space and encoding: a model of linear light re-encoded with its encoding
// (sRGB or a gamma), and pixels the model marks empty (coverage 0) transparent, by both
// renderers alike (kMaxLevels: the float arithmetic's order; the images are 8-bit).
TEST_F(GlRender, LinearModelsAndEmptyPixelsMatchTheCpu) {
  unsigned seed = 40;
  for (const Encoding& encoding : {Encoding::Srgb(), Encoding::Gamma(1.8)})
    for (const test::GlModelKind& kind : {test::GlModelKind{Basis::kHsh9, Factoring::kRgb, 3},
                                          test::GlModelKind{Basis::kPtm, Factoring::kPlane, 3}}) {
      Model model = test::GlTestModel(kind, 37, 29, seed++);
      model.linear_light = true;
      model.encoding = encoding;
      model.has_coverage = true;
      model.coverage = FloatBuffer(model.Pixels(), 1.0f);
      for (size_t p = 0; p < model.Pixels(); p += 7) model.coverage[p] = 0;
      GlRenderer gl(model);
      for (RenderMode mode : kModes) {
        SCOPED_TRACE(kind.Name() + " " + encoding.Name() + " " + RenderModeName(mode));
        RenderOptions o;
        o.mode = mode;
        o.light_in_object = kLights[1];
        const cv::Mat cpu = RenderModel(model, o);
        cv::Mat gpu;
        gl.Render(o, &gpu);
        const cv::Mat a = RenderToImage(gpu, model), b = RenderToImage(cpu, model);
        ASSERT_EQ(b.channels(), 4);  // Empty pixels: an alpha channel.
        const test::LevelDifference d = test::CompareLevels(a, b);
        EXPECT_LE(d.mean, kMaxMeanLevels);
        EXPECT_LE(d.max, kMaxLevels);
        EXPECT_EQ(b.at<cv::Vec4b>(0, 0), cv::Vec4b(0, 0, 0, 0));
      }
    }
}

TEST_F(GlRender, ALayerPerTextureGivesTheSameImages) {
  // The split that large models get (each texture within max_texture_bytes), forced here:
  // every layer in its own texture, the generated fetches addressing each.
  GlRendererOptions one_layer_each;
  one_layer_each.max_texture_bytes = 1;
  for (const test::GlModelKind& kind :
       {test::GlModelKind{Basis::kHsh16, Factoring::kRgb, 3},
        test::GlModelKind{Basis::kPtm, Factoring::kMalzbender, 3}}) {
    const Model model = test::GlTestModel(kind, 33, 21, 7);
    GlRenderer split(model, one_layer_each), whole(model);
    EXPECT_EQ(split.Textures(), split.Layers());
    EXPECT_EQ(whole.Textures(), 1);
    for (RenderMode mode : kModes) {
      SCOPED_TRACE(kind.Name() + " " + RenderModeName(mode));
      RenderOptions o;
      o.mode = mode;
      o.light_in_object = kLights[1];
      cv::Mat a, b;
      split.Render(o, &a);
      whole.Render(o, &b);
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
      EXPECT_LE(cv::norm(a, RenderModel(model, o), cv::NORM_INF),
                mode == RenderMode::kDefault ? kFloatTolerance : 1.0);
    }
  }
}

TEST_F(GlRender, ReadsBackTopRowFirstAndGreyAsOneChannel) {
  // Grey PTM whose constant term is the row index: row r renders as r / height everywhere.
  Model m = test::GlTestModel({Basis::kPtm, Factoring::kRgb, 1}, 5, 9, 3, 0.0f);
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c) m.CoeffsAt(r, c)[5] = static_cast<float>(r) / m.height;
  GlRenderer gl(m);
  cv::Mat out;
  gl.Render(RenderOptions{}, &out);
  ASSERT_EQ(out.type(), CV_32FC1);
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c)
      EXPECT_NEAR(out.at<float>(r, c), static_cast<float>(r) / m.height, 1e-6);
  RenderOptions normals;
  normals.mode = RenderMode::kNormals;
  gl.Render(normals, &out);
  EXPECT_EQ(out.type(), CV_32FC3);  // Derived modes draw grey models as RGB, as the CPU does.
}

TEST_F(GlRender, ReusesTheUploadedModelAndTheOutputBufferAcrossLights) {
  const Model m = test::GlTestModel({Basis::kHsh9, Factoring::kPlane, 3}, 32, 24, 9);
  GlRenderer gl(m);
  RenderOptions a, b;
  a.light_in_object = {0.4, 0.2, 0.9};
  b.light_in_object = {-0.5, -0.1, 0.6};
  cv::Mat first, second, out;
  gl.Render(a, &first);
  gl.Render(b, &out);
  const uchar* buffer = out.data;
  second = out.clone();
  gl.Render(a, &out);
  EXPECT_EQ(out.data, buffer);
  EXPECT_EQ(cv::norm(out, first, cv::NORM_INF), 0.0);  // Same light, same bits.
  EXPECT_GT(cv::norm(second, first, cv::NORM_INF), 1e-3);
}

TEST_F(GlRender, AModelBeyondTheTextureLimitIsAClearError) {
  Model m = test::GlTestModel({Basis::kPtm, Factoring::kRgb, 1}, 40000, 1, 1);
  try {
    GlRenderer gl(m);
    FAIL() << "a 40000-pixel-wide texture was accepted";
  } catch (const GlError& e) {
    EXPECT_NE(std::string(e.what()).find("GL_MAX_TEXTURE_SIZE"), std::string::npos) << e.what();
  }
}

TEST_F(GlRender, TheEglDevicePlatformRendersTheSameAsSurfaceless) {
  // The path a GPU without Mesa (NVIDIA's driver) takes; here Mesa's software device stands in.
  const Model m = test::GlTestModel({Basis::kHsh9, Factoring::kMalzbender, 3}, 40, 30, 21);
  RenderOptions o;
  o.mode = RenderMode::kSpecular;
  o.light_in_object = kLights[1];
  cv::Mat surfaceless, device;
  GlRenderer(m).Render(o, &surfaceless);
  EglContextOptions options;
  options.platform = EglPlatform::kDevice;
  options.allow_software_device = true;
  std::unique_ptr<EglContext> other;
  try {
    other = std::make_unique<EglContext>(options);
  } catch (const GlError& e) {
    GTEST_SKIP() << "no EGL device: " << e.what();
  }
  EXPECT_NE(other->Describe().find("device"), std::string::npos) << other->Describe();
  GlRenderer(m).Render(o, &device);
  EXPECT_LE(cv::norm(device, surfaceless, cv::NORM_INF), kFloatTolerance);
}

int RunPtm(const std::string& args, std::string* output) {
  const test::CommandResult r = test::RunCommand(std::string(PTM_BINARY) + " " + args);
  output->append(r.output);
  return r.code;
}

TEST_F(GlRender, CommandLineGpuRenderMatchesTheCpuRender) {
  test::TempDir dir;
  const Model m = test::GlTestModel({Basis::kPtm, Factoring::kMalzbender, 3}, 48, 40, 5);
  WriteNativeModel(dir / "model.exr", m);
  for (const char* mode : {"default", "specular"}) {
    const std::string common =
        (dir / "model.exr").string() + " --light -0.3,0.5,0.8 --mode " + mode + " -q -o ";
    std::string log;
    ASSERT_EQ(RunPtm("render " + common + (dir / "cpu.png").string(), &log), 0) << log;
    ASSERT_EQ(RunPtm("render --gpu " + common + (dir / "gpu.png").string(), &log), 0) << log;
    const cv::Mat cpu = cv::imread((dir / "cpu.png").string(), cv::IMREAD_UNCHANGED);
    const cv::Mat gpu = cv::imread((dir / "gpu.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(gpu.empty());
    ASSERT_EQ(gpu.size(), cpu.size());
    ASSERT_EQ(gpu.type(), cpu.type());
    const test::LevelDifference d = test::CompareLevels(gpu, cpu);
    EXPECT_LE(d.mean, kMaxMeanLevels) << mode;
    EXPECT_LE(d.max, kMaxLevels) << mode;
  }
}

}  // namespace
}  // namespace ptm
