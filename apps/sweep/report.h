// The outputs of `ptm bench`: the Pareto front, accuracy_vs_time.csv, accuracy_vs_time.md and
// the gnuplot figure accuracy_vs_time.png.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "apps/sweep/sweep.h"

namespace ptm::bench {

// Sets `pareto` on every eligible row that no other eligible row of the same stage and scene
// beats on both error and seconds (at most as large on both, smaller on one). Rows with a
// non-finite error are never eligible.
void MarkPareto(std::vector<BenchRow>* rows);

// Header row then one row per BenchRow: stage,scene,setting,error,error_unit,seconds,time_unit,
// repeats,pareto,eligible,psnr_db,detail. Classic locale, 17 significant digits, RFC 4180 quoting.
void WriteCsv(std::ostream& out, const std::vector<BenchRow>& rows);

struct ReportInfo {
  std::string command;                         // How the run was asked for.
  std::string date_utc;                        // "2024-05-01 10:12 UTC".
  unsigned hardware_threads = 0;
  double load_start = 0, load_end = 0;         // 1-minute load average.
  double seconds = 0;                          // Whole run, wall clock.
  int repeats = 1;
  std::vector<std::string> stages;             // In the order they ran.
  std::map<std::string, StageResult> results;  // Per stage: description and notes (rows unused).
};

// Tables per stage and scene (sorted by seconds, Pareto-best rows bold and marked "yes"), a
// summary of the front, the notes and the caveat about timings on shared machines.
void WriteMarkdown(std::ostream& out, const ReportInfo& info, const std::vector<BenchRow>& rows);

// Writes DIR/accuracy_vs_time.dat and .gp and runs gnuplot on them (one panel per stage, log
// seconds against error, the front marked) into DIR/accuracy_vs_time.png, atomically. Returns
// an empty string on success, else a warning saying why the png was skipped (never throws for
// a missing or failing gnuplot).
std::string WritePlot(const std::filesystem::path& dir, const std::vector<BenchRow>& rows,
                      std::filesystem::path* png);

}  // namespace ptm::bench
