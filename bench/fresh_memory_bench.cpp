// What holding N MiB costs on this machine, the measurement behind the fit's memory layout
// (bench/README.md): first touch of fresh anonymous memory in 4 KiB pages and in transparent
// huge pages, rewriting memory already touched, and writing then reading the same bytes
// through an unlinked file in a folder (the .ptm sink's scratch file, capture/base/raw_file.h).
// Usage: fresh_memory_bench [MIB] [FOLDER]   (defaults 151 MiB, /tmp). Prints ms per MiB for
// the first round and the median of 5; each round maps fresh memory. The first round is what
// a new process meets when the kernel hands out pages the host has not backed yet (on these
// machines free memory is handed back to the host, so that is common); later rounds reuse
// the pages the previous round freed.
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

constexpr size_t kHuge = size_t{2} << 20;

char* MapFresh(size_t bytes, bool huge) {
  void* raw = mmap(nullptr, bytes + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) std::exit(1);
  char* p = reinterpret_cast<char*>((reinterpret_cast<uintptr_t>(raw) + kHuge - 1) & ~(kHuge - 1));
  if (huge) madvise(p, bytes, MADV_HUGEPAGE);
  return p;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 151;
  const std::string dir = argc > 2 ? argv[2] : "/tmp";
  const size_t bytes = mib << 20;
  std::vector<double> small, huge, again, file;
  std::vector<char> chunk(size_t{1} << 20, 1);
  for (int round = 0; round < 5; ++round) {
    for (bool h : {false, true}) {
      char* p = MapFresh(bytes, h);
      auto t = Clock::now();
      for (size_t i = 0; i < bytes; i += 4096) p[i] = 1;
      (h ? huge : small).push_back(Ms(t) / mib);
      if (h) {
        t = Clock::now();
        std::memset(p, 2, bytes);
        again.push_back(Ms(t) / mib);
      }
      munmap(p, bytes);  // The alignment slack stays mapped; it was never touched.
    }
    const int fd = open(dir.c_str(), O_TMPFILE | O_RDWR, 0600);
    if (fd < 0) {
      std::perror(dir.c_str());
      return 1;
    }
    auto t = Clock::now();
    for (size_t off = 0; off < bytes; off += chunk.size())
      if (pwrite(fd, chunk.data(), chunk.size(), static_cast<off_t>(off)) != static_cast<ssize_t>(chunk.size())) return 1;
    for (size_t off = 0; off < bytes; off += chunk.size())
      if (pread(fd, chunk.data(), chunk.size(), static_cast<off_t>(off)) != static_cast<ssize_t>(chunk.size())) return 1;
    close(fd);
    file.push_back(Ms(t) / mib);
  }
  std::printf("%zu MiB, ms per MiB:                 first round   median of 5\n", mib);
  std::printf("  fresh memory, 4 KiB pages:          %8.3f      %8.3f\n", small[0], Median(small));
  std::printf("  fresh memory, huge pages:           %8.3f      %8.3f\n", huge[0], Median(huge));
  std::printf("  rewriting memory already touched:   %8.3f      %8.3f\n", again[0], Median(again));
  std::printf("  write + read back, unlinked file:   %8.3f      %8.3f  (%s)\n", file[0], Median(file), dir.c_str());
  return 0;
}
