#include "capture/base/memory.h"

#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "capture/base/error.h"

namespace ptm {
namespace {
constexpr const char* kLimitVariable = "PTM_MEMORY_LIMIT_MIB";

// MemAvailable in bytes, or 0 when /proc/meminfo does not say.
uint64_t MemAvailable() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  std::string unit;
  while (in >> key >> kib) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kib * 1024;
  }
  return 0;
}
}  // namespace

uint64_t AvailableMemoryBytes() {
  if (const char* limit = std::getenv(kLimitVariable); limit && *limit) {
    char* end = nullptr;
    const unsigned long long mib = std::strtoull(limit, &end, 10);
    if (*end != '\0' || mib > (std::numeric_limits<uint64_t>::max() >> 20))
      throw UsageError(std::string(kLimitVariable) + "='" + limit + "' is not a whole number of MiB");
    return static_cast<uint64_t>(mib) << 20;
  }
  const uint64_t available = MemAvailable();
  return available > 0 ? available : std::numeric_limits<uint64_t>::max();
}

std::string AvailableMemorySource() {
  const char* limit = std::getenv(kLimitVariable);
  return limit && *limit ? kLimitVariable : "MemAvailable in /proc/meminfo";
}

std::string MiB(uint64_t bytes) { return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB"; }

void CheckMemory(const std::string& file, const std::string& what, uint64_t needed) {
  const uint64_t available = AvailableMemoryBytes();
  if (needed > available)
    throw ResourceError(file + ": " + what + " needs " + MiB(needed) + ", more than the " + MiB(available) +
                        " available (" + AvailableMemorySource() + ")");
}

}  // namespace ptm
