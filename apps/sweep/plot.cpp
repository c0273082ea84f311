// accuracy_vs_time.png: gnuplot, run as a child process on a script written beside the data.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "apps/sweep/report.h"
#include "apps/sweep/scenes.h"
#include "capture/base/atomic_file.h"

extern char** environ;

namespace ptm::bench {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> StagesOf(const std::vector<BenchRow>& rows) {
  std::vector<std::string> stages;
  for (const BenchRow& r : rows)
    if (std::find(stages.begin(), stages.end(), r.stage) == stages.end()) stages.push_back(r.stage);
  return stages;
}

// gnuplot single-quoted string: a quote is doubled.
std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string Clean(std::string s) {  // Tabs and newlines would break the data file's columns.
  std::replace_if(s.begin(), s.end(), [](char c) { return c == '\t' || c == '\n'; }, ' ');
  return s;
}

// One data block per stage (gnuplot `index`): seconds, error, pareto, scene index, setting.
std::string DataFile(const std::vector<BenchRow>& rows, const std::vector<std::string>& stages) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(9);
  for (const std::string& stage : stages) {
    std::vector<std::string> scenes;
    out << "# " << stage << ": seconds\terror\tpareto\tscene\tsetting\n";
    for (const BenchRow& r : rows) {
      if (r.stage != stage || !std::isfinite(r.error) || !(r.seconds > 0)) continue;
      auto it = std::find(scenes.begin(), scenes.end(), r.scene);
      if (it == scenes.end()) it = scenes.insert(scenes.end(), r.scene);
      out << r.seconds << '\t' << r.error << '\t' << (r.pareto ? 1 : 0) << '\t' << (it - scenes.begin()) << '\t'
          << Clean(r.setting) << '\n';
    }
    out << "\n\n";
  }
  return out.str();
}

std::string Script(const std::vector<BenchRow>& rows, const std::vector<std::string>& stages, const fs::path& data,
                   const fs::path& png) {
  std::ostringstream g;
  g.imbue(std::locale::classic());
  const size_t n = stages.size();
  const int cols = n <= 2 ? static_cast<int>(n) : 2, lines = n <= 2 ? 1 : 2;
  g << "# ptm bench: one panel per stage, error against log seconds; filled: Pareto-best.\n"
    << "set terminal pngcairo size " << 800 * cols << "," << 620 * lines << " noenhanced font ',10'\n"
    << "if (!exists('out')) out = " << Quote(png.string()) << "\n"
    << "set output out\n"
    << "set datafile separator '\\t'\nset format x '%g'\nset format y '%g'\nset grid\nset logscale x\nset key top right font ',8'\n"
    << "set multiplot layout " << lines << "," << cols << " title 'ptm bench: error against time (lower left is better)'\n";
  for (size_t i = 0; i < n; ++i) {
    std::vector<std::string> scenes;
    double lo = INFINITY, hi = 0;
    int front = 0;
    std::string unit, time_unit;
    for (const BenchRow& r : rows) {
      if (r.stage != stages[i] || !std::isfinite(r.error) || !(r.seconds > 0)) continue;
      if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
      lo = std::min(lo, r.error), hi = std::max(hi, r.error), unit = r.error_unit, time_unit = r.time_unit;
      front += r.pareto;
    }
    g << "set title " << Quote(stages[i] + ": error (" + unit + ") against seconds") << "\n"
      << "set xlabel " << Quote("seconds, " + time_unit + " (log)") << "\nset ylabel " << Quote(unit) << "\n"
      << (lo > 0 && hi > 8 * lo ? "set logscale y\n" : "unset logscale y\n");
    if (scenes.empty()) {
      g << "set label 1 'no rows' at graph 0.5,0.5 center\nplot 1/0 notitle\nunset label 1\n";
      continue;
    }
    g << "plot ";
    for (size_t s = 0; s < scenes.size(); ++s)
      g << Quote(data.string()) << " index " << i << " using 1:($4==" << s << " ? $2 : 1/0) with points pt 6 ps 1.3 lc "
        << s + 1 << " title " << Quote(scenes[s]) << ", \\\n  ";
    for (size_t s = 0; s < scenes.size(); ++s)
      g << (s ? ", \\\n  " : "") << "'' index " << i << " using 1:($4==" << s << " && $3==1 ? $2 : 1/0) with points pt 7 ps 1.6 lc "
        << s + 1 << " title " << Quote(s == 0 ? "Pareto-best (filled)" : "");
    // Labels only where they stay legible; the markdown names every Pareto-best row.
    if (front <= 10) g << ", \\\n  '' index " << i << " using 1:($3==1 ? $2 : 1/0):5 with labels left offset 0.8,0.3 font ',7' notitle";
    g << "\n";
  }
  g << "unset multiplot\nset output\n";
  return g.str();
}

// Runs `gnuplot -e "out='OUTPUT'" SCRIPT` with its output in LOG. Returns -1 when gnuplot cannot be started.
int RunGnuplot(const fs::path& script, const fs::path& output, const fs::path& log, int* spawn_errno) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::string name = "gnuplot", e = "-e", set = "out=" + Quote(output.string()), arg = script.string();
  char* argv[] = {name.data(), e.data(), set.data(), arg.data(), nullptr};
  pid_t pid = 0;
  *spawn_errno = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (*spawn_errno != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace

std::string WritePlot(const fs::path& dir, const std::vector<BenchRow>& rows, fs::path* png) {
  png->clear();
  const std::vector<std::string> stages = StagesOf(rows);
  if (stages.empty()) return "no rows to plot: accuracy_vs_time.png skipped";
  const fs::path data = dir / "accuracy_vs_time.dat", script = dir / "accuracy_vs_time.gp",
                 log = dir / "gnuplot.log", target = dir / "accuracy_vs_time.png";
  AtomicFile out(target);
  WriteFileAtomic(data, DataFile(rows, stages));
  WriteFileAtomic(script, Script(rows, stages, data, target));
  int spawn_errno = 0;
  const int code = RunGnuplot(script, out.temp_path(), log, &spawn_errno);
  if (code == -1 || code == 127)
    return "gnuplot could not be started (" + std::string(code == -1 ? std::strerror(spawn_errno) : "not found") +
           "; Debian: gnuplot-nox): accuracy_vs_time.png skipped, the csv and md are complete";
  if (code != 0 || !fs::exists(out.temp_path()))
    return "gnuplot failed (exit " + std::to_string(code) + ", see " + log.string() + "): accuracy_vs_time.png skipped";
  out.Commit();
  fs::remove(log);
  *png = target;
  return {};
}

}  // namespace ptm::bench
