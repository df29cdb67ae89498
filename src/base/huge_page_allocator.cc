#include "src/base/huge_page_allocator.h"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace simucal {

namespace {

size_t RoundUp(size_t bytes) { return (bytes + kHugePageBytes - 1) & ~(kHugePageBytes - 1); }

}  // namespace

void* AllocateLarge(size_t bytes) {
  if (bytes < kHugePageMinBytes) return ::operator new(bytes);
  // Map one huge page more than needed, then unmap the unaligned head and
  // the tail: the block is exactly the 2 MiB-aligned rounded size.
  const size_t size = RoundUp(bytes);
  if (size < bytes || size + kHugePageBytes < size) throw std::bad_alloc();
  void* raw = ::mmap(nullptr, size + kHugePageBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t begin = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t aligned = (begin + kHugePageBytes - 1) & ~(uintptr_t{kHugePageBytes} - 1);
  if (aligned > begin) ::munmap(raw, aligned - begin);
  const uintptr_t tail = aligned + size, end = begin + size + kHugePageBytes;
  if (end > tail) ::munmap(reinterpret_cast<void*>(tail), end - tail);
  void* p = reinterpret_cast<void*>(aligned);
  ::madvise(p, size, MADV_HUGEPAGE);  // a hint: refused, the pages are ordinary
  return p;
}

void FreeLarge(void* p, size_t bytes) noexcept {
  if (p == nullptr) return;
  if (bytes < kHugePageMinBytes) {
    ::operator delete(p);
    return;
  }
  ::munmap(p, RoundUp(bytes));
}

void ReserveHugePageHeap(size_t bytes) {
  static bool done = false;
  if (done || bytes < kHugePageBytes) return;
  done = true;
  // Blocks below the mmap threshold come from the heap; memory freed at its
  // top is kept up to the trim threshold; the heap grows by the top pad
  // beyond a request.
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  ::mallopt(M_TOP_PAD, static_cast<int>(bytes));
  void* probe = std::malloc(kHugePageBytes);  // makes the heap grow by bytes
  if (probe == nullptr) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(probe) + kHugePageBytes - 1) & ~(uintptr_t{kHugePageBytes} - 1);
  const uintptr_t end = reinterpret_cast<uintptr_t>(::sbrk(0)) & ~(uintptr_t{kHugePageBytes} - 1);
  std::free(probe);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint, as above
}

}  // namespace simucal
