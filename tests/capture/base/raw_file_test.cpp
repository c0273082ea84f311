// RawFile (capture/base/raw_file.h): positional reads and writes from several threads, a scratch
// file that never has a name in its folder, and errors that name the file.
#include "capture/base/raw_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <numeric>
#include <thread>
#include <vector>

#include "capture/base/error.h"
#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

TEST(RawFile, ScratchRoundTripsDisjointWritesFromTwoThreadsAndLeavesNoName) {
  test::TempDir dir;
  RawFile scratch = RawFile::Scratch(dir.path());
  ASSERT_TRUE(scratch.is_open());
  EXPECT_TRUE(fs::is_empty(dir.path()));
  constexpr size_t kHalf = 300000;  // Two halves written out of order, one per thread.
  std::vector<uint32_t> data(2 * kHalf);
  std::iota(data.begin(), data.end(), 7u);
  std::thread second([&] { scratch.WriteAt(kHalf * 4, data.data() + kHalf, kHalf * 4); });
  scratch.WriteAt(0, data.data(), kHalf * 4);
  second.join();
  std::vector<uint32_t> back(data.size());
  scratch.ReadAt(0, back.data(), back.size() * 4);
  EXPECT_EQ(back, data);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(RawFile, ReadingPastTheEndIsAnErrorNotGarbage) {
  test::TempDir dir;
  RawFile scratch = RawFile::Scratch(dir.path());
  const char bytes[4] = {1, 2, 3, 4};
  scratch.WriteAt(0, bytes, 4);
  char back[8];
  EXPECT_THROW(scratch.ReadAt(0, back, 8), InputError);
}

TEST(RawFile, CreateWritesANamedFileAndErrorsNameTheTarget) {
  test::TempDir dir;
  {
    RawFile out = RawFile::Create(dir / "out.bin", "result.ptm");
    out.WriteAt(3, "def", 3);
    out.WriteAt(0, "abc", 3);
    out.Close();
  }
  std::ifstream in(dir / "out.bin", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "abcdef");
  try {
    RawFile::Create(dir / "no" / "such" / "folder.bin", "result.ptm");
    FAIL() << "opened a file in a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("result.ptm"), std::string::npos) << e.what();
  }
  try {
    RawFile::Scratch(dir / "missing");
    FAIL() << "a scratch file in a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ptm
