#include "common/huge_pages.h"

#include <sys/mman.h>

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
#ifdef MADV_HUGEPAGE
  madvise(reinterpret_cast<void*>(aligned), kHugePageBytes, MADV_HUGEPAGE);  // advice only
#endif
  return reinterpret_cast<void*>(aligned);
}

void UnmapHugePageBlock(void* block) { munmap(block, kHugePageBytes); }

}  // namespace wheelslam::common
