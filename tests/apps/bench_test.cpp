// `ptm bench` end to end on its --tiny subset: the csv has the promised columns and a finite
// error and positive seconds on every row, every stage has rows, the markdown marks at least
// one Pareto-best row per stage, and the png is drawn (or its absence explained).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

test::CommandResult Ptm(const std::string& args) { return test::RunCommand(std::string(PTM_BINARY) + " " + args); }

std::string Samples() { return std::string(PTM_SOURCE_DIR) + "/samples"; }

// One CSV record (RFC 4180 quoting, no embedded newlines).
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') fields.back() += '"', ++i;
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) fields.emplace_back();
    else fields.back() += c;
  }
  return fields;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Bench, TinyRunWritesCsvMarkdownAndPlotWithAParetoRowPerStage) {
  test::TempDir dir;
  const test::CommandResult r = Ptm("bench --tiny --quiet -o " + dir.path().string() + " --samples " + Samples());
  ASSERT_EQ(r.code, 0) << r.output;

  std::ifstream csv(dir / "accuracy_vs_time.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> header = SplitCsv(line);
  std::map<std::string, size_t> column;
  for (size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  for (const char* name : {"stage", "setting", "error", "error_unit", "seconds", "pareto"})
    ASSERT_TRUE(column.count(name)) << "missing column " << name << " in " << line;
  std::map<std::string, int> rows, pareto_rows;
  while (std::getline(csv, line)) {
    const std::vector<std::string> f = SplitCsv(line);
    ASSERT_EQ(f.size(), header.size()) << line;
    const double error = std::strtod(f[column["error"]].c_str(), nullptr);
    const double seconds = std::strtod(f[column["seconds"]].c_str(), nullptr);
    EXPECT_TRUE(std::isfinite(error) && error >= 0) << line;
    EXPECT_TRUE(std::isfinite(seconds) && seconds > 0) << line;
    EXPECT_FALSE(f[column["error_unit"]].empty()) << line;
    ++rows[f[column["stage"]]];
    pareto_rows[f[column["stage"]]] += f[column["pareto"]] == "1";
  }
  for (const char* stage : {"register", "lights", "fit", "render"}) {
    EXPECT_GE(rows[stage], 2) << stage;
    EXPECT_GE(pareto_rows[stage], 1) << stage;
  }

  // The markdown: a section per stage, each with at least one row marked Pareto-best.
  std::istringstream md(ReadText(dir / "accuracy_vs_time.md"));
  std::string stage;
  std::map<std::string, int> marked;
  while (std::getline(md, line)) {
    if (line.rfind("## ", 0) == 0) stage = line.substr(3);
    else if (line.rfind("| ", 0) == 0 && line.find("| **yes** |") != std::string::npos) ++marked[stage];
  }
  for (const char* s : {"register", "lights", "fit", "render"}) EXPECT_GE(marked[s], 1) << "section " << s;

  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0)
    EXPECT_GT(fs::file_size(dir / "accuracy_vs_time.png"), 1000u) << r.output;
  else
    EXPECT_NE(ReadText(dir / "accuracy_vs_time.md").find("png skipped"), std::string::npos);
}

TEST(Bench, RejectsUnknownStagesAndNamesAMissingSampleScene) {
  test::TempDir dir;
  const test::CommandResult usage = Ptm("bench --tiny -o " + dir.path().string() + " --stages fit,paint");
  EXPECT_EQ(usage.code, 1) << usage.output;
  EXPECT_NE(usage.output.find("paint"), std::string::npos) << usage.output;
  const test::CommandResult missing =
      Ptm("bench --tiny --stages fit -o " + dir.path().string() + " --samples " + (dir / "none").string());
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("relief.json"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(dir / "accuracy_vs_time.csv"));
}

}  // namespace
}  // namespace ptm
