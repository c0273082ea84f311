// The capture manifest: round trip, versioning, and the frame the fit's lights come from.
#include "capture/manifest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "capture/base/error.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

void Write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(Manifest, RoundTripKeepsEverythingAndPathsRelative) {
  test::TempDir dir;
  Capture c;
  c.kind = CaptureKind::kTurntable;
  CaptureImage a;
  a.path = dir / "images" / "a.png";
  a.light_in_camera = Eigen::Vector3d(0, 0.6, 0.8);
  a.turntable_deg = 0.0;
  a.arc_elevation_deg = 30.0;
  CaptureImage b;
  b.path = dir / "images" / "b.png";
  b.light_in_camera = Eigen::Vector3d(0.6, 0, 0.8);
  b.light_in_object = Eigen::Vector3d(0, 0.6, 0.8);
  b.turntable_deg = 90.0;
  b.highlight_px = Eigen::Vector2d(81.25, 20.5);  // The overrides of `ptm lights`.
  a.light_by_hand = true;
  c.images = {a, b};
  c.spheres.push_back({{12.5, 40}, 30});
  c.focal_length_px = 4000;
  c.encoding = Encoding::Gamma(1.8, "file tags: PNG gAMA 0.55556");
  c.valid_mask = dir / "masks" / "all.png";
  c.images[1].valid_mask = dir / "masks" / "b.png";
  WriteCapture(dir / "capture.json", c);
  std::ifstream in(dir / "capture.json");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("\"images/a.png\""), std::string::npos);
  Capture back = ReadCapture(dir / "capture.json");
  ASSERT_EQ(back.images.size(), 2u);
  EXPECT_EQ(back.kind, CaptureKind::kTurntable);
  EXPECT_EQ(back.images[0].path, a.path);
  EXPECT_EQ(*back.images[1].light_in_object, *b.light_in_object);
  EXPECT_EQ(*back.images[1].turntable_deg, 90.0);
  EXPECT_EQ(*back.images[0].arc_elevation_deg, 30.0);
  EXPECT_FALSE(back.images[1].arc_elevation_deg);
  EXPECT_EQ(*back.images[1].highlight_px, *b.highlight_px);
  EXPECT_FALSE(back.images[0].highlight_px);
  EXPECT_TRUE(back.images[0].light_by_hand);
  EXPECT_FALSE(back.images[1].light_by_hand);
  EXPECT_EQ(back.spheres[0].radius_px, 30);
  EXPECT_EQ(*back.focal_length_px, 4000);
  ASSERT_TRUE(back.encoding);
  EXPECT_TRUE(back.encoding->SameTransfer(*c.encoding));
  EXPECT_EQ(back.encoding->source, c.encoding->source);
  EXPECT_EQ(back.ValidMaskOf(0), c.valid_mask);
  EXPECT_EQ(back.ValidMaskOf(1), c.images[1].valid_mask);
  EXPECT_NE(text.find("\"masks/b.png\""), std::string::npos);
}

// Manifests written before the encoding was recorded read without one; a stated encoding reads
// as stated; an encoding that is none of srgb, linear or a gamma is an error naming the file.
TEST(Manifest, EncodingIsOptionalStatedOrAnErrorNamingTheFile) {
  test::TempDir dir;
  const std::string head = R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a.png"}])";
  Write(dir / "old.json", head + "}");
  EXPECT_FALSE(ReadCapture(dir / "old.json").encoding);
  Write(dir / "srgb.json", head + R"(, "encoding": "srgb"})");
  const Capture srgb = ReadCapture(dir / "srgb.json");
  ASSERT_TRUE(srgb.encoding);
  EXPECT_EQ(srgb.encoding->transfer, Transfer::kSrgb);
  EXPECT_EQ(srgb.encoding->source, "stated");
  Write(dir / "bad.json", head + R"(, "encoding": "adobe-rgb"})");
  try {
    ReadCapture(dir / "bad.json");
    FAIL() << "an unknown encoding was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("adobe-rgb"), std::string::npos) << e.what();
  }
}

// The transfers round-trip code values through linear light, and sRGB is the standard curve.
TEST(Encoding, TransfersInvertAndSrgbIsTheStandardCurve) {
  for (const Encoding& e : {Encoding::Srgb(), Encoding::Linear(), Encoding::Gamma(2.2)})
    for (float v : {0.0f, 0.01f, 0.2f, 0.5f, 0.9f, 1.0f}) EXPECT_NEAR(e.ToCode(e.ToLinear(v)), v, 1e-6f) << e.Name();
  EXPECT_NEAR(Encoding::Srgb().ToLinear(0.5f), 0.21404f, 1e-5f);  // IEC 61966-2-1.
  EXPECT_NEAR(Encoding::Gamma(2.2).ToLinear(0.5f), std::pow(0.5f, 2.2f), 1e-6f);
  const std::vector<float> table = Encoding::Srgb().DecodeTable(256);
  ASSERT_EQ(table.size(), 256u);
  EXPECT_EQ(table[255], 1.0f);
  Encoding e;
  EXPECT_TRUE(ParseEncoding("gamma 1.8", &e));
  EXPECT_EQ(e.transfer, Transfer::kGamma);
  EXPECT_NEAR(e.gamma, 1.8, 1e-12);
  EXPECT_TRUE(ParseEncoding("gamma=1", &e));
  EXPECT_TRUE(e.IsLinear());
  EXPECT_FALSE(ParseEncoding("gamma", &e));
  EXPECT_FALSE(ParseEncoding("gamma 0", &e));
  EXPECT_FALSE(ParseEncoding("gamma 2.2x", &e));
}

TEST(Manifest, TurntableLightsNeedRegistrationManualOnesDoNot) {
  Capture c;
  c.images.resize(1);
  c.images[0].path = "a.png";
  c.images[0].light_in_camera = Eigen::Vector3d(0, 0, 1);
  EXPECT_EQ(c.LightsInObject("m")[0], Eigen::Vector3d(0, 0, 1));
  c.kind = CaptureKind::kTurntable;
  EXPECT_THROW(c.LightsInObject("m"), InputError);
  c.images[0].light_in_camera.reset();
  c.kind = CaptureKind::kManual;
  EXPECT_THROW(c.LightsInObject("m"), InputError);
}

// Lamp positions: millimetres become pixels of the object plane, are written back in pixels, and
// give the light's direction at the centre point when it has none; turntable captures need
// theirs turned into the object frame by `ptm register`.
TEST(Manifest, LightPositionsReadInPixelsAndGiveTheDirection) {
  test::TempDir dir;
  Write(dir / "c.json", R"({"format": "ptmkit-capture", "format_version": 1, "position_units": "mm",
    "pixel_size_mm": 0.5, "images": [{"path": "a.png", "light_position_in_camera": [100, 0, 100]},
    {"path": "b.png", "light_in_camera": [0, 0, 1]}]})");
  const Capture c = ReadCapture(dir / "c.json");
  ASSERT_TRUE(c.images[0].light_position_in_camera);
  EXPECT_EQ(*c.images[0].light_position_in_camera, Eigen::Vector3d(200, 0, 200));
  EXPECT_TRUE(c.HasLightPositions());
  const auto lights = c.LightsInObject("c");
  EXPECT_NEAR((lights[0] - Eigen::Vector3d(1, 0, 1).normalized()).norm(), 0, 1e-15);
  const auto positions = c.LightPositionsInObject("c");
  EXPECT_TRUE(positions[0] && !positions[1]);
  WriteCapture(dir / "out.json", c);
  const Capture again = ReadCapture(dir / "out.json");
  EXPECT_EQ(*again.images[0].light_position_in_camera, Eigen::Vector3d(200, 0, 200));
  EXPECT_EQ(again.pixel_size_mm, 0.5);
  Capture turntable = c;
  turntable.kind = CaptureKind::kTurntable;
  turntable.images[0].light_in_object = Eigen::Vector3d(0, 0, 1);
  EXPECT_THROW(turntable.LightPositionsInObject("c"), InputError);
}

TEST(Manifest, RejectsUnknownVersionsAndMalformedFilesNamingThem) {
  test::TempDir dir;
  const std::string good_image = R"({"path": "a.png", "light_in_camera": [0, 0, 1]})";
  for (const std::string& text :
       {std::string("not json"), std::string("{}"), std::string(R"({"format": "ptmkit-capture"})"),
        R"({"format": "ptmkit-capture", "format_version": 2, "images": [)" + good_image + "]}",
        R"({"format": "ptmkit-capture", "format_version": "1", "images": [)" + good_image + "]}",
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": []})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": 3}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "kind": "robot", "images": [{"path": "a"}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_in_camera": [0, 0]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_in_camera": [0, 0, 0]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "highlight_px": [1]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "highlight_px": "here"}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_by_hand": 1, "light_in_camera": [0, 0, 1]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_by_hand": true}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_position_in_camera": [0, 0]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "images": [{"path": "a", "light_position_in_camera": [10, 0, -5]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "position_units": "mm", "images": [{"path": "a", "light_position_in_camera": [1, 0, 5]}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "position_units": "inch", "pixel_size_mm": 0.1, "images": [{"path": "a"}]})"),
        std::string(R"({"format": "ptmkit-capture", "format_version": 1, "pixel_size_mm": -1, "images": [{"path": "a"}]})")}) {
    Write(dir / "bad.json", text);
    try {
      ReadCapture(dir / "bad.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadCapture(dir / "missing.json"), InputError);
}

}  // namespace
}  // namespace ptm
