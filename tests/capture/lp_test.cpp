// .lp light-position files as they occur in the wild (formats.md).
#include "capture/lp.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "capture/base/error.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {

std::vector<LpEntry> Parse(const std::string& text) {
  std::istringstream in(text);
  return ReadLp(in, "lights.lp");
}

TEST(Lp, ReadsWindowsPathsSpacesAndNormalises) {
  auto e = Parse("3\r\nH:\\RTI\\jpeg-exports\\IMG_0498.jpg 0.5 0.0 0.5\r\n"
                 "my photo 2.png\t0 0 2\n/abs/path/c.tif -0.6 0.0 0.8\n");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0].name, "H:\\RTI\\jpeg-exports\\IMG_0498.jpg");
  EXPECT_EQ(LpBasename(e[0].name), "IMG_0498.jpg");
  EXPECT_NEAR(e[0].direction.norm(), 1.0, 1e-12);
  EXPECT_NEAR(e[0].direction.x(), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(e[1].name, "my photo 2.png");
  EXPECT_EQ(e[1].direction, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(LpBasename(e[2].name), "c.tif");
  EXPECT_DOUBLE_EQ(e[2].direction.x(), -0.6);
}

TEST(Lp, RejectsCountMismatchesAndMalformedLines) {
  for (const char* bad : {"", "x\n", "0\n", "2\na.png 0 0 1\n", "1\na.png 0 0 1\nb.png 0 0 1\n",
                          "1\na.png 0 0\n", "1\na.png 0 zero 1\n", "1\na.png 0 0 0\n", "1\n0 0 1\n",
                          "1\na.png nan 0 1\n", "99999999999\n"}) {
    try {
      Parse(bad);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("lights.lp"), std::string::npos) << e.what();
    }
  }
}

TEST(Lp, WriteThenReadIsExact) {
  test::TempDir dir;
  std::vector<LpEntry> entries{{"a b.png", Eigen::Vector3d(0.1, -0.2, 0.3).normalized()},
                               {"c.jpg", Eigen::Vector3d(-0.7, 0.1, 0.2).normalized()}};
  WriteLp(dir / "l.lp", entries);
  auto back = ReadLp(dir / "l.lp");
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].name, entries[i].name);
    EXPECT_EQ(back[i].direction, entries[i].direction);  // 17 digits round-trip doubles.
  }
}

TEST(Lp, ResolvesImagesByBasenameWhenTheWrittenPathDoesNotExist) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "imgs");
  std::ofstream(dir / "imgs" / "IMG_1.jpg") << "x";
  std::ofstream(dir / "beside.png") << "x";
  EXPECT_EQ(ResolveLpImage("C:\\capture\\beside.png", dir.path()), dir / "beside.png");
  EXPECT_EQ(ResolveLpImage("H:\\RTI\\IMG_1.jpg", dir.path(), dir / "imgs"), dir / "imgs" / "IMG_1.jpg");
  EXPECT_EQ(ResolveLpImage("imgs/IMG_1.jpg", dir.path()), dir / "imgs/IMG_1.jpg");
  EXPECT_TRUE(ResolveLpImage("missing.png", dir.path(), dir / "imgs").empty());
}

}  // namespace
}  // namespace ptm
