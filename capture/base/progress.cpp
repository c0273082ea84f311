#include "capture/base/progress.h"

#include <cstdio>

namespace ptm {
namespace {
std::atomic<bool> g_quiet{false};
constexpr auto kFirstDrawAfter = std::chrono::milliseconds(1000);
constexpr auto kRedrawEvery = std::chrono::milliseconds(250);
}  // namespace

void Progress::SetQuiet(bool quiet) { g_quiet = quiet; }
bool Progress::Quiet() { return g_quiet; }

Progress::Progress(std::string label, long total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet || g_quiet) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  if (drawn_) Draw(done_.load(), true);
}

void Progress::Advance(long steps) { Set(done_.fetch_add(steps) + steps); }

void Progress::Set(long done) {
  done_ = done;
  if (quiet_) return;
  auto now = std::chrono::steady_clock::now();
  if (now - start_ < kFirstDrawAfter) return;
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_draw_ < kRedrawEvery) return;
  last_draw_ = now;
  Draw(done, false);
}

void Progress::Draw(long done, bool final) {
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "\r%s: %ld/%ld (%.0f%%) %.1f s%s", label_.c_str(), done, total_,
               total_ > 0 ? 100.0 * done / total_ : 100.0, seconds, final ? "\n" : "");
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace ptm
