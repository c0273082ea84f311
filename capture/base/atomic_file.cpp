#include "capture/base/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <mutex>
#include <sstream>

#include "capture/base/error.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
// The temporary files in flight, for the signal handler: a fixed table, so that the handler
// touches no lock and no allocation (unlink and raise are async-signal-safe).
constexpr int kSlots = 256;
struct Slot {
  std::atomic<bool> claimed{false};  // Owned by an AtomicFile.
  std::atomic<bool> live{false};     // `path` is complete and names a temporary to remove.
  char path[4096];
};
Slot g_slots[kSlots];

// SIGINT, SIGTERM, SIGHUP: remove every temporary in flight, then die of the signal as
// before (default action), so the exit status still says what happened.
void RemoveTemporariesAndDie(int sig) {
  for (Slot& slot : g_slots)
    if (slot.live.load(std::memory_order_acquire)) ::unlink(slot.path);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void InstallHandlers() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;  // nohup, say.
    struct sigaction action {};
    action.sa_handler = RemoveTemporariesAndDie;
    sigemptyset(&action.sa_mask);
    ::sigaction(sig, &action, nullptr);
  }
}

// A slot for `temp`, or -1 when the table is full or the path too long (the file then only
// lacks the clean-up on a signal).
int Track(const fs::path& temp) {
  static std::once_flag once;
  std::call_once(once, InstallHandlers);
  std::error_code ec;
  const std::string absolute = fs::absolute(temp, ec).string();
  if (ec) return -1;
  if (absolute.size() >= sizeof(Slot::path)) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_slots[i].claimed.compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_slots[i].path, absolute.c_str(), absolute.size() + 1);
    g_slots[i].live.store(true, std::memory_order_release);
    return i;
  }
  return -1;
}

void Untrack(int slot) {
  if (slot < 0) return;
  g_slots[slot].live.store(false, std::memory_order_release);
  g_slots[slot].claimed.store(false, std::memory_order_release);
}

fs::path TempPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  fs::path dir = target.parent_path();
  std::ostringstream name_stream;
  name_stream << '.' << target.stem().string() << ".tmp" << ::getpid() << '_' << counter++
              << target.extension().string();
  const std::string name = name_stream.str();
  return dir.empty() ? fs::path(name) : dir / name;
}
}  // namespace

AtomicFile::AtomicFile(const fs::path& target)
    : target_(target), temp_(TempPathFor(target)), slot_(Track(temp_)) {}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  Untrack(slot_);
}

void AtomicFile::Commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) throw InputError(target_.string(), "cannot write: " + ec.message());
  committed_ = true;
  Untrack(slot_);  // After the rename: a signal in between finds no temporary to remove.
  slot_ = -1;
}

void WriteStreamAtomic(const fs::path& target, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(target);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(target.string(), "cannot open for writing");
    write(out);
    out.flush();
    if (!out) throw InputError(target.string(), "write failed (disk full?)");
  }
  file.Commit();
}

void WriteFileAtomic(const fs::path& target, std::string_view contents) {
  WriteStreamAtomic(target, [&](std::ostream& out) {
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  });
}

void EnsureDirectory(const fs::path& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir.string(), "cannot create folder");
}

}  // namespace ptm
