#include "frontend/terrain_map.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace wheelslam::frontend {
namespace {

constexpr int kTileBits = 2;                    // 4 x 4 cells per tile
constexpr int kTileSide = 1 << kTileBits;
constexpr int kCellsPerTile = kTileSide * kTileSide;
constexpr int kLevels = 8;                      // 8 x 4 bits of Morton code
constexpr int32_t kTileBias = 1 << 15;          // tile coordinate offset to unsigned 16 bits
constexpr int kFanout = 16;

uint32_t Spread16(uint32_t v) {  // abcd -> 0a0b0c0d
  v &= 0xFFFF;
  v = (v | (v << 8)) & 0x00FF00FF;
  v = (v | (v << 4)) & 0x0F0F0F0F;
  v = (v | (v << 2)) & 0x33333333;
  v = (v | (v << 1)) & 0x55555555;
  return v;
}
uint32_t Compact16(uint32_t v) {
  v &= 0x55555555;
  v = (v | (v >> 1)) & 0x33333333;
  v = (v | (v >> 2)) & 0x0F0F0F0F;
  v = (v | (v >> 4)) & 0x00FF00FF;
  v = (v | (v >> 8)) & 0x0000FFFF;
  return v;
}

}  // namespace

// Inner nodes hold children; leaves (level kLevels) hold one tile of cells.
struct TerrainMap::Node {
  int32_t refs = 1;
  bool leaf = false;
  union {
    Node* children[kFanout];
    TerrainCell cells[kCellsPerTile];
  };
  explicit Node(bool is_leaf) : leaf(is_leaf) {
    if (leaf) {
      for (TerrainCell& c : cells) c = TerrainCell();
    } else {
      for (Node*& c : children) c = nullptr;
    }
  }
};

namespace {

using Node = TerrainMap::Node;

void Release(Node* node) {
  if (node == nullptr || --node->refs > 0) return;
  if (!node->leaf) {
    for (Node* child : node->children) Release(child);
  }
  delete node;
}

Node* Clone(const Node* node) {
  Node* copy = new Node(node->leaf);
  if (node->leaf) {
    std::memcpy(static_cast<void*>(copy->cells), node->cells, sizeof(node->cells));
  } else {
    for (int i = 0; i < kFanout; ++i) {
      copy->children[i] = node->children[i];
      if (copy->children[i] != nullptr) ++copy->children[i]->refs;
    }
  }
  return copy;
}

uint32_t TileKey(int32_t cell_north, int32_t cell_east) {
  const int32_t tn = (cell_north >> kTileBits) + kTileBias;  // arithmetic shift: floor
  const int32_t te = (cell_east >> kTileBits) + kTileBias;
  if (tn < 0 || tn >= 2 * kTileBias || te < 0 || te >= 2 * kTileBias) {
    throw std::out_of_range("terrain map: cell (" + std::to_string(cell_north) + ", " +
                            std::to_string(cell_east) + ") is beyond the map's range");
  }
  return (Spread16(static_cast<uint32_t>(tn)) << 1) | Spread16(static_cast<uint32_t>(te));
}

int CellIndex(int32_t cell_north, int32_t cell_east) {
  return (cell_north & (kTileSide - 1)) * kTileSide + (cell_east & (kTileSide - 1));
}

int Nibble(uint32_t key, int level) { return (key >> (4 * (kLevels - 1 - level))) & 0xF; }

}  // namespace

TerrainMap::~TerrainMap() { Release(root_); }

TerrainMap::TerrainMap(const TerrainMap& other) : root_(other.root_) {
  if (root_ != nullptr) ++root_->refs;
  other.DropCache();  // the other's path is shared from now on
}

TerrainMap& TerrainMap::operator=(const TerrainMap& other) {
  if (this != &other) {
    Node* old = root_;
    root_ = other.root_;
    if (root_ != nullptr) ++root_->refs;
    Release(old);
    other.DropCache();
    DropCache();
  }
  return *this;
}

TerrainMap::TerrainMap(TerrainMap&& other) noexcept
    : root_(other.root_), cache_leaf_(other.cache_leaf_), cache_key_(other.cache_key_) {
  other.root_ = nullptr;
  other.cache_leaf_ = nullptr;
}

TerrainMap& TerrainMap::operator=(TerrainMap&& other) noexcept {
  if (this != &other) {
    Release(root_);
    root_ = other.root_;
    cache_leaf_ = other.cache_leaf_;
    cache_key_ = other.cache_key_;
    other.root_ = nullptr;
    other.cache_leaf_ = nullptr;
  }
  return *this;
}

const TerrainCell* TerrainMap::Find(int32_t cell_north, int32_t cell_east) const {
  const uint32_t key = TileKey(cell_north, cell_east);
  const Node* node = (cache_leaf_ != nullptr && cache_key_ == key) ? cache_leaf_ : nullptr;
  if (node == nullptr) {
    node = root_;
    for (int level = 0; level < kLevels && node != nullptr; ++level) {
      node = node->children[Nibble(key, level)];
    }
    if (node == nullptr) return nullptr;
  }
  const TerrainCell& cell = node->cells[CellIndex(cell_north, cell_east)];
  return cell.count > 0 ? &cell : nullptr;
}

TerrainCell& TerrainMap::Mutable(int32_t cell_north, int32_t cell_east) {
  const uint32_t key = TileKey(cell_north, cell_east);
  if (cache_leaf_ != nullptr && cache_key_ == key) {
    return cache_leaf_->cells[CellIndex(cell_north, cell_east)];
  }
  Node** slot = &root_;
  for (int level = 0; level <= kLevels; ++level) {
    Node* node = *slot;
    if (node == nullptr) {
      node = new Node(level == kLevels);
      *slot = node;
    } else if (node->refs > 1) {  // shared with another particle: copy before writing
      Node* copy = Clone(node);
      --node->refs;
      node = copy;
      *slot = node;
    }
    if (level == kLevels) break;
    slot = &node->children[Nibble(key, level)];
  }
  cache_leaf_ = *slot;
  cache_key_ = key;
  return cache_leaf_->cells[CellIndex(cell_north, cell_east)];
}

void TerrainMap::ForEach(
    const std::function<void(int32_t, int32_t, const TerrainCell&)>& f) const {
  struct Walker {
    const std::function<void(int32_t, int32_t, const TerrainCell&)>& f;
    void Walk(const Node* node, int level, uint32_t prefix) const {
      if (node == nullptr) return;
      if (node->leaf) {
        const int32_t tn = static_cast<int32_t>(Compact16(prefix >> 1)) - kTileBias;
        const int32_t te = static_cast<int32_t>(Compact16(prefix)) - kTileBias;
        for (int i = 0; i < kCellsPerTile; ++i) {
          if (node->cells[i].count > 0) {
            f(tn * kTileSide + i / kTileSide, te * kTileSide + i % kTileSide, node->cells[i]);
          }
        }
        return;
      }
      for (int c = 0; c < kFanout; ++c) Walk(node->children[c], level + 1, (prefix << 4) | c);
    }
  };
  Walker{f}.Walk(root_, 0, 0);
}

size_t TerrainMap::CellCount() const {
  size_t n = 0;
  ForEach([&n](int32_t, int32_t, const TerrainCell&) { ++n; });
  return n;
}

}  // namespace wheelslam::frontend
