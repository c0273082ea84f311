// ptm bench [--quick] -o DIR: accuracy against time of the settings of every stage, on
// simulated scenes with ground truth (apps/sweep/sweep.h).
#include <cstdio>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/sweep/sweep.h"

namespace ptm {
namespace {

struct BenchCommandOptions {
  std::string output;          // DIR.
  std::string samples;         // Scene folder, or empty.
  bench::BenchOptions bench;
};

void Run(BenchCommandOptions& o) {
  bench::BenchOptions& b = o.bench;
  b.out_dir = o.output;
  b.samples_dir = o.samples;
  b.quiet = cli::QuietRequested();
  b.Check();
  const bench::BenchSummary s = bench::RunBench(b);
  for (const std::string& w : s.warnings) std::fprintf(stderr, "bench: warning: %s\n", w.c_str());
  if (!cli::QuietRequested()) {
    int pareto = 0;
    for (const bench::BenchRow& r : s.rows) pareto += r.pareto;
    std::fprintf(stderr, "bench: %zu rows (%d Pareto-best) in %s: %s, %s%s%s\n", s.rows.size(), pareto,
                 cli::FormatSeconds(s.seconds).c_str(), s.csv.c_str(), s.markdown.c_str(), s.png.empty() ? "" : ", ",
                 s.png.c_str());
  }
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  auto o = std::make_shared<BenchCommandOptions>();
  bench::BenchOptions& b = o->bench;
  CLI::App* cmd = app.add_subcommand(
      "bench", "Accuracy against time of each stage's settings on simulated scenes: DIR/accuracy_vs_time.{csv,md,png}");
  cmd->add_option("-o,--output", o->output, "Folder for the reports, the simulated scenes (scenes/) and models/")->required();
  cmd->add_flag("--quick", b.quick, "Fewer scenes and settings, two repeats: under 10 minutes on 2 cores");
  cmd->add_flag("--tiny", b.tiny, "Two or three settings per stage on small light sets, one repeat (tests)");
  cmd->add_option("--stages", b.stages, "Stages to sweep, comma-separated: register, lights, fit, render")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--repeat", b.repeat, "Timed runs per setting, seconds are their median (0: 3; --quick 2; --tiny 1)")
      ->capture_default_str();
  cmd->add_option("--samples", o->samples, "Folder of the sample scenes (default: ./samples, else the source tree's)");
  cmd->add_flag("!--no-plot", b.plot, "Do not draw accuracy_vs_time.png (gnuplot)");
  cmd->add_option("--threads", b.threads, "Threads of every stage (0: all cores)")->capture_default_str();
  cli::AddQuietFlag(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace ptm
