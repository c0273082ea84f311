// RunBench: the stages in pipeline order, the Pareto front, the three reports.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include "apps/sweep/report.h"
#include "apps/sweep/scenes.h"
#include "capture/base/atomic_file.h"
#include "capture/base/error.h"

namespace ptm::bench {
namespace {

const std::vector<std::string> kStages = {"register", "lights", "fit", "render"};

double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  in.imbue(std::locale::classic());
  double load = 0;
  in >> load;
  return load;
}

std::string DateUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[64];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M UTC", &tm);
  return text;
}

std::string CommandLine(const BenchOptions& o) {
  std::string c = "ptm bench -o " + o.out_dir.string();
  if (o.quick) c += " --quick";
  if (o.tiny) c += " --tiny";
  if (o.stages != kStages) {
    c += " --stages ";
    for (size_t i = 0; i < o.stages.size(); ++i) c += (i ? "," : "") + o.stages[i];
  }
  if (o.repeat > 0) c += " --repeat " + std::to_string(o.repeat);
  if (o.threads > 0) c += " --threads " + std::to_string(o.threads);
  return c;
}

}  // namespace

void BenchOptions::Check() const {
  if (out_dir.empty()) throw UsageError("bench: -o DIR is required");
  if (stages.empty()) throw UsageError("--stages: name at least one of register, lights, fit, render");
  for (size_t i = 0; i < stages.size(); ++i) {
    if (std::find(kStages.begin(), kStages.end(), stages[i]) == kStages.end())
      throw UsageError("--stages: unknown stage '" + stages[i] + "' (register, lights, fit, render)");
    if (std::find(stages.begin(), stages.begin() + i, stages[i]) != stages.begin() + i)
      throw UsageError("--stages: '" + stages[i] + "' named twice");
  }
  if (repeat < 0 || repeat > 100) throw UsageError("--repeat must be between 1 and 100 (0: the mode's default)");
  if (threads < 0) throw UsageError("--threads must be 0 (all cores) or more");
}

BenchSummary RunBench(const BenchOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  EnsureDirectory(options.out_dir);
  ReportInfo info;
  info.command = CommandLine(options);
  info.date_utc = DateUtc();
  info.hardware_threads = std::thread::hardware_concurrency();
  info.load_start = LoadAverage();
  info.repeats = options.Repeats();
  Say(options, info.command + ": load average " + Fixed(info.load_start, 2) + ", " +
                   std::to_string(info.repeats) + " repeat(s) per setting");
  BenchSummary summary;
  for (const std::string& stage : kStages) {
    if (std::find(options.stages.begin(), options.stages.end(), stage) == options.stages.end()) continue;
    Say(options, "stage " + stage);
    StageResult r = stage == "register" ? SweepRegister(options)
                    : stage == "lights" ? SweepLights(options)
                    : stage == "fit"    ? SweepFit(options)
                                        : SweepRender(options);
    summary.rows.insert(summary.rows.end(), r.rows.begin(), r.rows.end());
    r.rows.clear();
    info.stages.push_back(stage);
    info.results[stage] = std::move(r);
  }
  MarkPareto(&summary.rows);
  info.load_end = LoadAverage();
  info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.csv = options.out_dir / "accuracy_vs_time.csv";
  summary.markdown = options.out_dir / "accuracy_vs_time.md";
  WriteStreamAtomic(summary.csv, [&](std::ostream& out) { WriteCsv(out, summary.rows); });
  if (options.plot) {
    const std::string warning = WritePlot(options.out_dir, summary.rows, &summary.png);
    if (!warning.empty()) summary.warnings.push_back(warning);
  }
  WriteStreamAtomic(summary.markdown, [&](std::ostream& out) {
    WriteMarkdown(out, info, summary.rows);
    for (const std::string& w : summary.warnings) out << "Note: " << w << "\n";
  });
  summary.seconds = info.seconds;
  return summary;
}

}  // namespace ptm::bench
