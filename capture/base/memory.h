// How much memory the process may still take, for refusing work before allocating it: a big
// model read whole by a renderer, say (apps/cmd_render.cpp, apps/cmd_view.cpp).
#pragma once

#include <cstdint>
#include <string>

namespace ptm {

// Bytes available to this process: PTM_MEMORY_LIMIT_MIB when set (a limit for tests, or for
// sharing the machine), else the kernel's MemAvailable (/proc/meminfo), else no limit
// (UINT64_MAX). Throws UsageError for a PTM_MEMORY_LIMIT_MIB that is not a whole number.
uint64_t AvailableMemoryBytes();
// Where that number comes from, for messages ("MemAvailable", "PTM_MEMORY_LIMIT_MIB").
std::string AvailableMemorySource();

// Throws ResourceError "<file>: <what> needs N MiB, more than the M MiB available (<source>)"
// when `needed` exceeds AvailableMemoryBytes().
void CheckMemory(const std::string& file, const std::string& what, uint64_t needed);

// "123 MiB" (rounded up).
std::string MiB(uint64_t bytes);

}  // namespace ptm
