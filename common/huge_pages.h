// Memory in 2 MiB blocks advised for transparent huge pages. A page fault costs microseconds
// (tens of them in a virtual machine); structures of hundreds of MiB that grow as a filter runs
// would otherwise take one per 4 KiB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace wheelslam::common {

constexpr size_t kHugePageBytes = size_t{2} << 20;

/// kHugePageBytes of zeroed memory aligned to kHugePageBytes, advised for huge pages (plain pages
/// where the kernel offers none). Throws std::bad_alloc.
void* MapHugePageBlock();
void UnmapHugePageBlock(void* block);

/// Advises the whole huge pages inside [begin, end) for transparent huge pages (advice only:
/// nothing happens where the kernel offers none).
void AdviseHugePages(const void* begin, const void* end);

/// For a process about to allocate much small and medium memory (call first thing in main):
/// glibc's heap then grows in 64 MiB steps (address space, not memory), keeps blocks up to
/// 32 MiB rather than mapping each on its own, and its first ~80 MiB are advised for huge pages.
void PrepareHugePageHeap();

/// A growing array of trivially copyable T kept in 2 MiB blocks that never move: growing copies
/// nothing, and new elements are zero bytes. sizeof(T) must be a power of two.
template <class T>
class BlockArray {
  static_assert(std::is_trivially_copyable_v<T>, "elements are raw memory");
  static_assert((sizeof(T) & (sizeof(T) - 1)) == 0, "elements must tile a block exactly");

 public:
  static constexpr size_t kPerBlock = kHugePageBytes / sizeof(T);

  BlockArray() = default;
  ~BlockArray() {
    for (T* block : blocks_) UnmapHugePageBlock(block);
  }
  BlockArray(const BlockArray&) = delete;
  BlockArray& operator=(const BlockArray&) = delete;
  BlockArray(BlockArray&& other) noexcept : blocks_(std::move(other.blocks_)), size_(other.size_) {
    other.blocks_.clear();
    other.size_ = 0;
  }

  size_t size() const { return size_; }
  T& operator[](size_t i) const { return blocks_[i / kPerBlock][i % kPerBlock]; }
  /// Appends a zeroed element; returns its index.
  size_t Grow() {
    if (size_ == blocks_.size() * kPerBlock) {
      blocks_.reserve(blocks_.size() + 1);
      blocks_.push_back(static_cast<T*>(MapHugePageBlock()));
    }
    return size_++;
  }
  size_t bytes() const { return blocks_.size() * kHugePageBytes; }

 private:
  std::vector<T*> blocks_;
  size_t size_ = 0;
};

}  // namespace wheelslam::common
