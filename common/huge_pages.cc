#include "common/huge_pages.h"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdlib>
#include <new>

namespace wheelslam::common {

void* MapHugePageBlock() {
  // Map twice the size and trim to an aligned block.
  void* raw = mmap(nullptr, 2 * kHugePageBytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t begin = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t end = begin + 2 * kHugePageBytes;
  const uintptr_t aligned = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  if (aligned > begin) munmap(raw, aligned - begin);
  if (end > aligned + kHugePageBytes) {
    munmap(reinterpret_cast<void*>(aligned + kHugePageBytes), end - aligned - kHugePageBytes);
  }
  void* block = reinterpret_cast<void*>(aligned);
  AdviseHugePages(block, static_cast<char*>(block) + kHugePageBytes);
  return block;
}

void UnmapHugePageBlock(void* block) { munmap(block, kHugePageBytes); }

void AdviseHugePages(const void* begin, const void* end) {
  const uintptr_t first = (reinterpret_cast<uintptr_t>(begin) + kHugePageBytes - 1) &
                          ~(kHugePageBytes - 1);
  const uintptr_t last = reinterpret_cast<uintptr_t>(end) & ~(kHugePageBytes - 1);
#ifdef MADV_HUGEPAGE
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

void PrepareHugePageHeap() {
  // A page fault costs about 10 us in a virtual machine, and a run of a few hundred particles
  // touches a few thousand 4 KiB pages of heap; with huge pages a fault brings in 2 MiB.
  constexpr size_t kStep = size_t{64} << 20;
  mallopt(M_TOP_PAD, static_cast<int>(kStep));
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kStep / 2));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(2 * kStep));
  void* first = std::malloc(kStep / 4);  // more than the heap has free: it grows by the pad
  AdviseHugePages(first, sbrk(0));
  std::free(first);
}

}  // namespace wheelslam::common
