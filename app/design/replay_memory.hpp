// Memory for whole-log columns. A 10-minute log is ~1.2 MB per column; touching fresh
// 4 KiB pages costs ~10 us each on the virtual machines we build on (measured
// 2026-12-13: 64 MiB in 166 ms with 4 KiB pages, 4 ms with transparent huge pages), which
// was most of the replay's parse time. Large blocks are therefore mapped 2 MiB-aligned
// and advised as huge pages; small ones come from operator new.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace exotune::replay {

template <class T>
struct BigAllocator {
  using value_type = T;
  static constexpr std::size_t kHuge = std::size_t{2} << 20;
  static constexpr std::size_t kThreshold = std::size_t{1} << 20;

  BigAllocator() = default;
  template <class U>
  BigAllocator(const BigAllocator<U>&) noexcept {}

  static std::size_t Rounded(std::size_t bytes) { return (bytes + kHuge - 1) / kHuge * kHuge; }

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
#if defined(__linux__)
    if (bytes >= kThreshold) {
      const std::size_t size = Rounded(bytes);
      void* m =
          mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (m == MAP_FAILED) throw std::bad_alloc();
      const auto base = reinterpret_cast<std::uintptr_t>(m);
      const std::uintptr_t aligned = (base + kHuge - 1) / kHuge * kHuge;
      if (aligned > base) munmap(m, aligned - base);
      const std::uintptr_t tail = aligned + size;
      const std::uintptr_t end = base + size + kHuge;
      if (end > tail) munmap(reinterpret_cast<void*>(tail), end - tail);
      madvise(reinterpret_cast<void*>(aligned), size, MADV_HUGEPAGE);
      return reinterpret_cast<T*>(aligned);
    }
#endif
    return static_cast<T*>(::operator new(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
#if defined(__linux__)
    if (bytes >= kThreshold) {
      munmap(p, Rounded(bytes));
      return;
    }
#endif
    ::operator delete(p);
  }
  template <class U>
  bool operator==(const BigAllocator<U>&) const noexcept {
    return true;
  }
};

// A whole-log column.
template <class T>
using Column = std::vector<T, BigAllocator<T>>;

}  // namespace exotune::replay
