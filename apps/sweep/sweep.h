// The accuracy-versus-time sweep behind `ptm bench`: for each stage (register, lights, fit,
// render) the settings that trade accuracy for time, run on simulated scenes with ground truth.
// Every row is one setting on one scene: an error (lower is better, with its unit) and the
// median seconds of repeated runs in this process. report.h turns rows into the csv, the
// markdown tables (Pareto-best rows marked) and the gnuplot figure.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ptm::bench {

struct BenchOptions {
  std::filesystem::path out_dir;       // Where scenes/, models/ and the reports go.
  std::filesystem::path samples_dir;   // Scene files (relief.json, ...); empty: samples/ here, else the source tree's.
  std::vector<std::string> stages = {"register", "lights", "fit", "render"};  // Stages to sweep.
  bool quick = false;                  // Fewer scenes and settings, two repeats (< 10 min on 2 cores).
  bool tiny = false;                   // A handful of settings on small light sets (tests, seconds).
  int repeat = 0;                      // Timed repeats per setting (0: 3, quick 2, tiny 1).
  bool plot = true;                    // Draw accuracy_vs_time.png with gnuplot.
  int threads = 0;                     // Threads of every stage (0: all cores).
  bool quiet = false;                  // No progress on stderr.

  int Repeats() const { return repeat > 0 ? repeat : tiny ? 1 : quick ? 2 : 3; }
  // Throws UsageError naming the first bad option.
  void Check() const;
};

struct BenchRow {
  std::string stage;       // register | lights | fit | render.
  std::string scene;       // The scene (Pareto-best is decided within stage and scene).
  std::string setting;     // What was varied, in words.
  double error = 0;        // Lower is better.
  std::string error_unit;  // "levels RMSE", "deg", "px", "levels MAD".
  double seconds = 0;      // Median over the repeats.
  std::string time_unit;   // What one `seconds` covers ("fit + write, 40 images 400x300").
  int repeats = 0;
  bool eligible = true;    // False when part of the run failed (left out of the Pareto front).
  bool pareto = false;     // No eligible row of the same stage and scene beats it on both.
  double psnr_db = 0;      // Fit rows: the same held-out error as PSNR (0: not applicable).
  std::string detail;      // Worst case, failures, file size: free text for the tables.
};

// What a stage sweep returns: its rows and what it could not measure (with the reason).
struct StageResult {
  std::vector<BenchRow> rows;
  std::vector<std::string> notes;  // Skipped rows and caveats, for the markdown.
  std::string description;         // One paragraph: scenes, error, timing.
};

// A stage's settings and scenes depend on the options' mode (full, quick, tiny).
StageResult SweepFit(const BenchOptions& options);
StageResult SweepLights(const BenchOptions& options);
StageResult SweepRender(const BenchOptions& options);
StageResult SweepRegister(const BenchOptions& options);

struct BenchSummary {
  std::vector<BenchRow> rows;
  std::vector<std::string> warnings;   // Non-fatal: a skipped plot.
  std::filesystem::path csv, markdown, png;  // png empty when skipped.
  double seconds = 0;
};

// Runs the stages asked for and writes DIR/accuracy_vs_time.{csv,md,png} (atomically).
// Throws InputError when a sample scene is missing, like the stages it calls.
BenchSummary RunBench(const BenchOptions& options);

}  // namespace ptm::bench
