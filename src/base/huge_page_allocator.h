// Storage for large arrays (a parsed log, a read buffer) on huge pages.
//
// On the virtual machines this runs on a page fault costs about 11 us: the
// first touch of a 4 KiB page, so filling 5.6 MB of freshly allocated
// memory took 15 ms, half of `calibrate` on a 100 Hz run. Memory mapped on
// its own, 2 MiB-aligned and advised MADV_HUGEPAGE faults once per 2 MiB:
// the same 5.6 MB in 0.7-1.1 ms. Smaller blocks (below kHugePageMinBytes)
// come from operator new as usual. Where the kernel refuses huge pages
// (transparent_hugepage "never") the memory is ordinary, nothing else
// changes.
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>

namespace simucal {

inline constexpr size_t kHugePageBytes = size_t{2} << 20;
// Below this a block is not worth a 2 MiB page (a quarter of one: at most
// 1.75 MiB of address space, untouched, is mapped in vain).
inline constexpr size_t kHugePageMinBytes = size_t{256} << 10;

// bytes of memory: huge-page mapped from kHugePageMinBytes on, else from
// operator new. Throws std::bad_alloc.
void* AllocateLarge(size_t bytes);
// Frees what AllocateLarge(bytes) returned (the same bytes).
void FreeLarge(void* p, size_t bytes) noexcept;

// The same for everything else the process allocates (turn copies, Ceres'
// Jacobians, the covariance's SVD): grows malloc's main heap once by
// `bytes` of address space (nothing is touched) and advises it
// MADV_HUGEPAGE, with blocks up to 32 MiB served from the heap and freed
// memory kept in it, so a block freed and allocated again faults no more.
// For a program's main before its first thread; the arithmetic of what
// runs after it is unchanged, only where its memory comes from. Calling it
// twice does nothing more.
void ReserveHugePageHeap(size_t bytes);

// A std::allocator that takes its blocks from AllocateLarge: for the
// vectors of a parsed log, which are reserved once and filled.
template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}
  T* allocate(size_t n) {
    if (n > static_cast<size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(AllocateLarge(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) noexcept { FreeLarge(p, n * sizeof(T)); }
  // resize(n) and vector(n) leave elements of trivial types uninitialised
  // (default-initialised): a log's arrays are filled right after they are
  // sized, and zeroing them first was one more pass over all of them.
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T, class U>
bool operator==(const HugePageAllocator<T>&, const HugePageAllocator<U>&) noexcept {
  return true;
}
template <class T, class U>
bool operator!=(const HugePageAllocator<T>&, const HugePageAllocator<U>&) noexcept {
  return false;
}

}  // namespace simucal
