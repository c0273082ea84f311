// A std::vector allocator for the model's large arrays. Above 1 MiB it maps memory with
// MAP_POPULATE, so the pages are faulted in by one kernel call rather than one fault per page
// on first touch: on the sandboxed machines this project runs on, first-touch faults cost
// about 2.8 ms per MiB (bench/README.md), which is most of a 2048x2048 fit's overhead; with
// MAP_POPULATE it is about half. Small arrays use the ordinary heap.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <new>
#include <vector>

namespace ptm {

template <typename T>
struct LargeAllocator {
  using value_type = T;
  static constexpr size_t kThresholdBytes = 1u << 20;

  LargeAllocator() = default;
  template <typename U>
  LargeAllocator(const LargeAllocator<U>&) {}

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kThresholdBytes) return static_cast<T*>(::operator new(bytes));
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kThresholdBytes) ::operator delete(p);
    else munmap(p, bytes);
  }
  template <typename U>
  bool operator==(const LargeAllocator<U>&) const { return true; }
};

using FloatBuffer = std::vector<float, LargeAllocator<float>>;

}  // namespace ptm
