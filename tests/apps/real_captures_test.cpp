// The real photographs in ../shared/data/real-captures (issue 21), skipped when the folder is
// absent: the held-out protocol of its README (every 8th light, index 3, 11, ..., left out of
// the fit; the mean of the per-light PSNRs at those lights).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;
using Result = test::CommandResult;

Result Ptm(const std::string& args) {
  return test::RunCommand(std::string(PTM_BINARY) + " " + args);
}

const fs::path kReal = PTM_SHARED_DIR "/data/real-captures";

// Writes train.lp and heldout.lp of `capture`'s dirs.lp into `out` (names resolve by basename).
void SplitLp(const fs::path& lp, const fs::path& out) {
  std::ifstream in(lp);
  std::string line;
  std::getline(in, line);  // The count.
  std::vector<std::string> train, heldout;
  for (int i = 0; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string name;
    double x, y, z;
    if (!(fields >> name >> x >> y >> z)) continue;
    (i++ % 8 == 3 ? heldout : train).push_back(line);
  }
  for (auto [name, lines] : {std::pair{"train.lp", train}, std::pair{"heldout.lp", heldout}}) {
    std::ofstream file(out / name);
    file << lines.size() << "\n";
    for (const std::string& l : lines) file << l << "\n";
  }
}

double MeanHeldOutPsnr(const fs::path& model, const fs::path& heldout, const fs::path& images,
                       const std::string& extra = "") {
  const Result r = Ptm("evaluate " + model.string() + " " + heldout.string() + " --images " +
                       images.string() + extra);
  EXPECT_EQ(r.code, 0) << r.output;
  const std::string key = "mean of the per-light PSNRs ";
  const size_t at = r.output.find(key);
  if (at == std::string::npos) return -1;
  return std::stod(r.output.substr(at + key.size()));
}

// A hand-held capture fitted as if lit from a dome read 8.3, 13.1 and 18.6 dB at held-out
// lights (diameters 1, 2, 4) against 29.6 dB as distant lights, with exit 0. A stated dome
// must now either predict the held-out photographs (lit from that dome) about as well as
// distant lights do, or be refused, exit 3, with the error it measured. "About": the check
// lets the lamps through within 2% RMS (0.17 dB) at the capture's own lights, left out one at
// a time; held-out lights generalise differently, so 0.5 dB in all.
TEST(RealCaptures, ADomeTheImagesContradictIsRefusedWithWhatWasMeasured) {
  const fs::path dir = kReal / "realrti-item3";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " is absent";
  test::TempDir tmp;
  SplitLp(dir / "dirs.lp", tmp.path());
  const std::string fit =
      "fit " + (tmp.path() / "train.lp").string() + " --images " + dir.string() + " -q -o ";
  // Like with like: the near-lamp fits are polynomial (the learned kind takes distant lights
  // only), so the distant baseline is auto among the polynomial bases.
  ASSERT_EQ(Ptm(fit + (tmp.path() / "distant.exr").string() + " --no-learned").code, 0);
  const double distant =
      MeanHeldOutPsnr(tmp.path() / "distant.exr", tmp.path() / "heldout.lp", dir);
  for (const char* diameter : {"1", "2", "4", "16"}) {
    const fs::path model = tmp.path() / (std::string("dome") + diameter + ".exr");
    const Result r = Ptm(fit + model.string() + " --dome-diameter " + diameter);
    if (r.code == 0) {
      const double near = MeanHeldOutPsnr(model, tmp.path() / "heldout.lp", dir,
                                          std::string(" --dome-diameter ") + diameter);
      EXPECT_GE(near, distant - 0.5) << "--dome-diameter " << diameter;
    } else {
      EXPECT_EQ(r.code, 3) << r.output;
      EXPECT_NE(r.output.find("near lamps do not explain"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("with distant lights"), std::string::npos) << r.output;
      EXPECT_FALSE(fs::exists(model)) << model;
      // The user may insist.
      EXPECT_EQ(
          Ptm(fit + model.string() + " --dome-diameter " + diameter + " --no-lamp-check").code, 0);
    }
  }
}

}  // namespace
}  // namespace ptm
