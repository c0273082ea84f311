// Progress on stderr for work that takes more than a second ("fit: image 12/30"), silent with
// --quiet. Redraws at most a few times a second; prints nothing for work that ends quickly.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace ptm {

// Seconds of the steady clock since `start`: what the stages report as their timings.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class Progress {
 public:
  // `label` names the work ("fit", "simulate"); `total` is the number of steps.
  Progress(std::string label, long total, bool quiet);
  ~Progress();  // Finishes the line if anything was drawn.
  void Advance(long steps = 1);  // Thread-safe.
  void Set(long done);
  // Global switch set by the CLI's --quiet; Progress objects created after it stay silent.
  static void SetQuiet(bool quiet);
  static bool Quiet();

 private:
  void Draw(long done, bool final);
  std::string label_;
  long total_;
  bool quiet_;
  std::atomic<long> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool drawn_ = false;
  std::mutex mutex_;
};

}  // namespace ptm
