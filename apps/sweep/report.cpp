#include "apps/sweep/report.h"

#include <algorithm>
#include <cmath>
#include <locale>
#include <ostream>
#include <sstream>

#include "apps/sweep/scenes.h"

namespace ptm::bench {
namespace {

bool Beats(const BenchRow& a, const BenchRow& b) {
  return a.error <= b.error && a.seconds <= b.seconds && (a.error < b.error || a.seconds < b.seconds);
}

bool Usable(const BenchRow& r) { return r.eligible && std::isfinite(r.error) && std::isfinite(r.seconds); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string Number(double v) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(17);
  out << v;
  return out.str();
}

// Significant digits for tables: enough to tell settings apart.
std::string Short(double v) {
  if (!std::isfinite(v)) return "n/a";
  const double a = std::abs(v);
  return Fixed(v, a >= 100 ? 1 : a >= 10 ? 2 : a >= 1 ? 3 : a >= 0.01 ? 4 : 6);
}

std::string Seconds(double s) { return s >= 1 ? Fixed(s, 2) : s >= 0.01 ? Fixed(s, 4) : Fixed(s, 6); }

std::vector<std::string> ScenesOf(const std::vector<BenchRow>& rows, const std::string& stage) {
  std::vector<std::string> scenes;
  for (const BenchRow& r : rows)
    if (r.stage == stage && std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
  return scenes;
}

std::vector<const BenchRow*> RowsOf(const std::vector<BenchRow>& rows, const std::string& stage, const std::string& scene) {
  std::vector<const BenchRow*> out;
  for (const BenchRow& r : rows)
    if (r.stage == stage && r.scene == scene) out.push_back(&r);
  std::stable_sort(out.begin(), out.end(), [](const BenchRow* a, const BenchRow* b) { return a->seconds < b->seconds; });
  return out;
}

void WriteTable(std::ostream& out, const std::vector<const BenchRow*>& rows) {
  const bool psnr = std::any_of(rows.begin(), rows.end(), [](const BenchRow* r) { return r->psnr_db > 0; });
  const BenchRow& first = *rows.front();
  double fastest = rows.front()->seconds;
  out << "| setting | error (" << first.error_unit << ") |" << (psnr ? " PSNR dB |" : "") << " seconds | x fastest | "
      << "detail | Pareto-best |\n|---|---|" << (psnr ? "---|" : "") << "---|---|---|---|\n";
  for (const BenchRow* r : rows) {
    const std::string b = r->pareto ? "**" : "";
    out << "| " << b << r->setting << b << " | " << b << Short(r->error) << b << " |";
    if (psnr) out << " " << Fixed(r->psnr_db, 2) << " |";
    out << " " << Seconds(r->seconds) << " | " << (fastest > 0 ? Fixed(r->seconds / fastest, 1) : "-") << " | "
        << r->detail << (r->eligible ? "" : " (not eligible)") << " | " << (r->pareto ? "**yes**" : "") << " |\n";
  }
  out << "\nSeconds: " << first.time_unit << ", median of " << first.repeats << " run" << (first.repeats > 1 ? "s" : "")
      << ".\n\n";
}

void WriteSummary(std::ostream& out, const ReportInfo& info, const std::vector<BenchRow>& rows) {
  out << "## The Pareto-best settings\n\n| stage | scene | error unit | Pareto-best, fastest first: setting (error, seconds) |\n"
         "|---|---|---|---|\n";
  for (const std::string& stage : info.stages)
    for (const std::string& scene : ScenesOf(rows, stage)) {
      std::string front;
      const std::vector<const BenchRow*> group = RowsOf(rows, stage, scene);
      for (const BenchRow* r : group)
        if (r->pareto) front += std::string(front.empty() ? "" : "; ") + r->setting + " (" + Short(r->error) + ", " + Seconds(r->seconds) + " s)";
      out << "| " << stage << " | " << scene << " | " << group.front()->error_unit << " | " << front << " |\n";
    }
  out << "\n";
}

}  // namespace

void MarkPareto(std::vector<BenchRow>* rows) {
  for (BenchRow& r : *rows) {
    r.pareto = Usable(r);
    for (const BenchRow& other : *rows)
      if (r.pareto && &other != &r && Usable(other) && other.stage == r.stage && other.scene == r.scene && Beats(other, r))
        r.pareto = false;
  }
}

void WriteCsv(std::ostream& out, const std::vector<BenchRow>& rows) {
  out << "stage,scene,setting,error,error_unit,seconds,time_unit,repeats,pareto,eligible,psnr_db,detail\n";
  for (const BenchRow& r : rows) {
    out << CsvField(r.stage) << ',' << CsvField(r.scene) << ',' << CsvField(r.setting) << ',' << Number(r.error) << ','
        << CsvField(r.error_unit) << ',' << Number(r.seconds) << ',' << CsvField(r.time_unit) << ',' << r.repeats << ','
        << (r.pareto ? 1 : 0) << ',' << (r.eligible ? 1 : 0) << ',' << (r.psnr_db > 0 ? Number(r.psnr_db) : "") << ','
        << CsvField(r.detail) << '\n';
  }
}

void WriteMarkdown(std::ostream& out, const ReportInfo& info, const std::vector<BenchRow>& rows) {
  out << "# Accuracy versus time\n\n"
      << "`" << info.command << "`, " << info.date_utc << ": " << rows.size() << " rows in " << Fixed(info.seconds / 60, 1)
      << " minutes on " << info.hardware_threads << " hardware threads, load average " << Fixed(info.load_start, 2)
      << " at the start and " << Fixed(info.load_end, 2) << " at the end.\n\n"
      << "Every stage runs on scenes simulated in-process from `samples/` (in `DIR/scenes/`), so each "
         "setting is measured against ground truth. Errors are lower-is-better, in the unit each table "
         "names. Seconds are medians of " << info.repeats << " repeat" << (info.repeats > 1 ? "s" : "")
      << " measured in this process. **Timings on the shared 2-core machines are noisy** (other work "
         "competes for the cores, and the load above says how much): compare ratios within one run "
         "(the \"x fastest\" column), not absolute seconds across runs or machines.\n\n"
      << "**Pareto-best** rows (bold, \"yes\"): no other eligible row of the same stage and scene has "
         "an error at most as large and a time at most as short, better in one of the two. Choosing "
         "among them is trading accuracy for time; any other row is beaten on both by one of them.\n\n";
  WriteSummary(out, info, rows);
  for (const std::string& stage : info.stages) {
    out << "## " << stage << "\n\n";
    const auto it = info.results.find(stage);
    if (it != info.results.end() && !it->second.description.empty()) out << it->second.description << "\n\n";
    for (const std::string& scene : ScenesOf(rows, stage)) {
      out << "### " << stage << ": " << scene << "\n\n";
      WriteTable(out, RowsOf(rows, stage, scene));
    }
    if (it != info.results.end())
      for (const std::string& note : it->second.notes) out << "* " << note << "\n";
    if (it != info.results.end() && !it->second.notes.empty()) out << "\n";
  }
}

}  // namespace ptm::bench
