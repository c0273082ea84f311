// A std::vector allocator for the large arrays (models, the fit's .ptm sink). Memory comes
// zeroed (mmap above 1 MiB, calloc below) and element construction without arguments is a
// no-op, so `FloatBuffer(n)` is n zeros without a write pass: the pages are first touched by
// whoever fills them, usually the fitter's parallel loops, instead of by one thread zeroing
// them all. Above 1 MiB the mapping is aligned to 2 MiB and asks for transparent huge pages
// (MADV_HUGEPAGE): on the sandboxed machines this project runs on, first-touch faults of 4 KiB
// pages cost about 2.5 ms per MiB, most of a 2048x2048 fit's overhead; with huge pages the
// faults are 512 times fewer and what remains is the kernel zeroing the memory (bench/README.md).
// Where huge pages are unavailable madvise fails harmlessly.
//
// The one trap of the no-op construction: a vector shrunk and then grown again within its
// capacity keeps its old values rather than zeros. Allocate afresh (as Model::Allocate does)
// or use assign() to reset.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <type_traits>
#include <utility>
#include <new>
#include <vector>

namespace ptm {

namespace internal {
inline constexpr size_t kHugePage = size_t{2} << 20;
inline size_t RoundUpToHugePage(size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

// `bytes` rounded up to 2 MiB, mapped at a 2 MiB boundary, huge pages requested.
inline void* MapLarge(size_t bytes) {
  const size_t size = RoundUpToHugePage(bytes);
  void* raw = mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t start = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t aligned = (start + kHugePage - 1) / kHugePage * kHugePage;
  if (aligned > start) munmap(raw, aligned - start);  // Trim to exactly [aligned, aligned + size).
  if (const size_t tail = start + size + kHugePage - (aligned + size); tail > 0)
    munmap(reinterpret_cast<void*>(aligned + size), tail);
  void* p = reinterpret_cast<void*>(aligned);
  madvise(p, size, MADV_HUGEPAGE);
  return p;
}
inline void UnmapLarge(void* p, size_t bytes) { munmap(p, RoundUpToHugePage(bytes)); }
}  // namespace internal

template <typename T>
struct LargeAllocator {
  using value_type = T;
  static constexpr size_t kThresholdBytes = 1u << 20;

  LargeAllocator() = default;
  template <typename U>
  LargeAllocator(const LargeAllocator<U>&) {}

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes >= kThresholdBytes) return static_cast<T*>(internal::MapLarge(bytes));
    void* p = std::calloc(n == 0 ? 1 : n, sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes >= kThresholdBytes) internal::UnmapLarge(p, bytes);
    else std::free(p);
  }
  // Value-initialisation leaves the (already zero) memory alone; with arguments, as usual.
  template <typename U>
  void construct(U* p) noexcept {
    static_assert(std::is_trivially_default_constructible_v<U>, "LargeAllocator holds trivial types only");
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <typename U>
  bool operator==(const LargeAllocator<U>&) const { return true; }
};

using FloatBuffer = std::vector<float, LargeAllocator<float>>;

}  // namespace ptm
