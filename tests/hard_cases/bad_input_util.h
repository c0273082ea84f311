// Shared by the bad-input tests: running the real `ptm` binary on a damaged file and checking
// what the house rules promise: the exit code (2 bad input, 3 numerical failure), a message
// that names the file, and no output (nor a temporary file) left behind.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace ptm::bad {
namespace fs = std::filesystem;

inline test::CommandResult Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

// The path quoted for the shell (built by appending: GCC 12 warns falsely on "'" + string).
inline std::string Q(const fs::path& p) {
  std::string quoted(1, '\'');
  quoted += p.string();
  quoted += '\'';
  return quoted;
}

inline std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline void WriteBytes(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Every regular file under `dir` (none when it does not exist).
inline std::vector<fs::path> FilesUnder(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  return files;
}

// `ptm args` must exit with `code`, name `file` (its full path as given) in its message, and
// leave no file in `out_dir`, the folder its outputs would have gone to.
inline void ExpectRejected(const std::string& args, int code, const fs::path& file,
                           const fs::path& out_dir, const std::string& problem = "") {
  SCOPED_TRACE("ptm " + args);
  const test::CommandResult r = Ptm(args);
  EXPECT_EQ(r.code, code) << r.output;
  EXPECT_NE(r.output.find(file.string()), std::string::npos)
      << "message does not name " << file << ": " << r.output;
  if (!problem.empty()) {
    EXPECT_NE(r.output.find(problem), std::string::npos) << r.output;
  }
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
  for (const fs::path& f : FilesUnder(out_dir)) ADD_FAILURE() << "left behind: " << f;
}

}  // namespace ptm::bad
