#include "frontend/terrain_map.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace wheelslam::frontend {
namespace {

constexpr int kTileBits = 2;  // 4 x 4 cells per tile
constexpr int kTileSide = 1 << kTileBits;
constexpr int kCellsPerTile = kTileSide * kTileSide;
constexpr int kFanout = 16;   // 4 x 4 children per inner node
constexpr uint32_t kChunkBits = 12;
constexpr uint32_t kChunkSize = 1u << kChunkBits;

// The region of a depth-d map, per axis: tiles [Origin(d), Origin(d) + 4^d). Growing by a level
// puts the old region at child digit 1 of the new one: Origin(d+1) = Origin(d) - 4^d.
constexpr int64_t Span(int depth) { return int64_t{1} << (2 * depth); }
struct OriginTable {
  int64_t value[TerrainMap::kMaxDepth + 1];
  constexpr OriginTable() : value() {
    for (int d = 1; d <= TerrainMap::kMaxDepth; ++d) value[d] = value[d - 1] - Span(d - 1);
  }
};
constexpr OriginTable kOrigins;
inline int64_t Origin(int depth) { return kOrigins.value[depth]; }

int CellSlot(int32_t cell_north, int32_t cell_east) {
  return (cell_north & (kTileSide - 1)) * kTileSide + (cell_east & (kTileSide - 1));
}

}  // namespace

struct TerrainMapStore::Inner {
  uint32_t children[kFanout];
};

struct TerrainMapStore::Leaf {
  TerrainCell cells[kCellsPerTile];
};

// Chunked so that references stay valid as the pool grows; index 0 is "null". The owner token
// (0: free) and the collector's mark live in dense arrays beside the nodes, so that a sweep reads
// 8 bytes a node, not a whole tile.
template <class T>
struct TerrainMapStore::Pool {
  std::vector<std::unique_ptr<T[]>> chunks;
  std::vector<uint32_t> owner;
  std::vector<uint32_t> mark;
  std::vector<uint32_t> free_list;
  uint32_t used = 1;

  T& operator[](uint32_t index) { return chunks[index >> kChunkBits][index & (kChunkSize - 1)]; }
  const T& operator[](uint32_t index) const {
    return chunks[index >> kChunkBits][index & (kChunkSize - 1)];
  }
  uint32_t Allocate() {
    if (!free_list.empty()) {
      const uint32_t index = free_list.back();
      free_list.pop_back();
      return index;
    }
    if (used >= (static_cast<uint64_t>(chunks.size()) << kChunkBits)) {
      if (chunks.size() >= (size_t{1} << (32 - kChunkBits))) {
        throw std::length_error("terrain map store: more than 2^32 nodes");
      }
      chunks.push_back(std::unique_ptr<T[]>(new T[kChunkSize]));
      owner.resize(chunks.size() << kChunkBits, 0);
      mark.resize(chunks.size() << kChunkBits, 0);
    }
    return used++;
  }
  size_t allocated() const { return used - 1 - free_list.size(); }
};

TerrainMapStore::TerrainMapStore()
    : inner_(std::make_unique<Pool<Inner>>()), leaves_(std::make_unique<Pool<Leaf>>()) {}
TerrainMapStore::~TerrainMapStore() = default;

TerrainMap TerrainMapStore::NewMap() {
  TerrainMap map;
  map.token = next_token_++;
  return map;
}

TerrainMap TerrainMapStore::Share(TerrainMap* map) {
  if (next_token_ > 0xFFFFFFF0u) throw std::length_error("terrain map store: tokens exhausted");
  TerrainMap copy = *map;
  copy.token = next_token_++;
  copy.path_token = 0;
  map->token = next_token_++;  // the source loses write access to what is now shared
  map->path_token = 0;
  return copy;
}

uint32_t TerrainMapStore::NewInner(uint32_t owner) {
  const uint32_t index = inner_->Allocate();
  Inner& node = (*inner_)[index];
  std::memset(node.children, 0, sizeof node.children);
  inner_->owner[index] = owner;
  inner_->mark[index] = 0;
  ++allocated_since_gc_;
  return index;
}

uint32_t TerrainMapStore::NewLeaf(uint32_t owner) {
  const uint32_t index = leaves_->Allocate();
  Leaf& leaf = (*leaves_)[index];
  for (TerrainCell& c : leaf.cells) c = TerrainCell();
  leaves_->owner[index] = owner;
  leaves_->mark[index] = 0;
  ++allocated_since_gc_;
  return index;
}

void TerrainMapStore::Grow(TerrainMap* map, int64_t tile_north, int64_t tile_east) {
  for (;;) {
    const int64_t o = Origin(map->depth), s = Span(map->depth);
    if (tile_north >= o && tile_north < o + s && tile_east >= o && tile_east < o + s) return;
    if (map->depth >= TerrainMap::kMaxDepth) {
      throw std::out_of_range("terrain map: tile (" + std::to_string(tile_north) + ", " +
                              std::to_string(tile_east) + ") is beyond the map's range");
    }
    const uint32_t root = NewInner(map->token);
    (*inner_)[root].children[1 * 4 + 1] = map->root;
    map->root = root;
    ++map->depth;
    map->path_token = 0;
  }
}

const TerrainCell* TerrainMapStore::Find(TerrainMap* map, int32_t cell_north,
                                         int32_t cell_east) const {
  const int64_t tn = cell_north >> kTileBits, te = cell_east >> kTileBits;  // floor
  const int slot = CellSlot(cell_north, cell_east);
  if (map->read_leaf != 0 && map->read_tile_north == tn && map->read_tile_east == te) {
    const TerrainCell& cell = (*leaves_)[map->read_leaf].cells[slot];
    return cell.exists != 0 ? &cell : nullptr;
  }
  if (map->root == 0) return nullptr;
  const int d = map->depth;
  const int64_t o = Origin(d), s = Span(d);
  if (tn < o || tn >= o + s || te < o || te >= o + s) return nullptr;
  const uint64_t un = static_cast<uint64_t>(tn - o), ue = static_cast<uint64_t>(te - o);
  // Start below the levels shared with the map's own last written path, when that is valid.
  int level = 0;
  uint32_t node = map->root;
  if (map->path_token == map->token) {
    const uint64_t pn = static_cast<uint64_t>(map->path_tile_north - o);
    const uint64_t pe = static_cast<uint64_t>(map->path_tile_east - o);
    const uint64_t diff = (un ^ pn) | (ue ^ pe);
    level = diff == 0 ? d : d - 1 - (63 - __builtin_clzll(diff)) / 2;
    node = map->path[level];
  }
  for (; level < d; ++level) {
    const int shift = 2 * (d - 1 - level);
    const int child = static_cast<int>(((un >> shift) & 3) * 4 + ((ue >> shift) & 3));
    node = (*inner_)[node].children[child];
    if (node == 0) return nullptr;
  }
  map->read_leaf = node;
  map->read_tile_north = tn;
  map->read_tile_east = te;
  const TerrainCell& cell = (*leaves_)[node].cells[slot];
  return cell.exists != 0 ? &cell : nullptr;
}

void TerrainMapStore::Prefetch(const TerrainMap& map, int32_t cell_north,
                               int32_t cell_east) const {
  const int64_t tn = cell_north >> kTileBits, te = cell_east >> kTileBits;
  if (map.read_leaf != 0 && map.read_tile_north == tn && map.read_tile_east == te) {
    __builtin_prefetch(&(*leaves_)[map.read_leaf].cells[CellSlot(cell_north, cell_east)]);
  } else if (map.path_token == map.token && map.depth > 0) {
    __builtin_prefetch(&(*inner_)[map.path[map.depth - 1]].children[0]);
  }
}

TerrainCell& TerrainMapStore::Mutable(TerrainMap* map, int32_t cell_north, int32_t cell_east) {
  const int64_t tn = cell_north >> kTileBits, te = cell_east >> kTileBits;
  if (map->root == 0) {
    map->root = NewInner(map->token);
    map->depth = 1;
    map->path_token = 0;
  }
  Grow(map, tn, te);
  const int d = map->depth;
  const int64_t o = Origin(d);
  const uint64_t un = static_cast<uint64_t>(tn - o), ue = static_cast<uint64_t>(te - o);
  int level = 0;
  if (map->path_token == map->token) {
    const uint64_t pn = static_cast<uint64_t>(map->path_tile_north - o);
    const uint64_t pe = static_cast<uint64_t>(map->path_tile_east - o);
    const uint64_t diff = (un ^ pn) | (ue ^ pe);
    if (diff == 0) {
      map->read_leaf = map->path[d];
      map->read_tile_north = tn;
      map->read_tile_east = te;
      return (*leaves_)[map->path[d]].cells[CellSlot(cell_north, cell_east)];
    }
    level = d - 1 - (63 - __builtin_clzll(diff)) / 2;
  } else {
    if (inner_->owner[map->root] != map->token) {  // shared root: copy it first
      const uint32_t copy = NewInner(map->token);
      std::memcpy((*inner_)[copy].children, (*inner_)[map->root].children,
                  sizeof(Inner::children));
      map->root = copy;
    }
    map->path[0] = map->root;
  }
  uint32_t node = map->path[level];
  for (; level < d; ++level) {
    const int shift = 2 * (d - 1 - level);
    const int slot = static_cast<int>(((un >> shift) & 3) * 4 + ((ue >> shift) & 3));
    uint32_t child = (*inner_)[node].children[slot];
    const bool leaf_level = level == d - 1;
    if (child == 0) {
      child = leaf_level ? NewLeaf(map->token) : NewInner(map->token);
      (*inner_)[node].children[slot] = child;
    } else if ((leaf_level ? leaves_->owner[child] : inner_->owner[child]) != map->token) {
      const uint32_t copy = leaf_level ? NewLeaf(map->token) : NewInner(map->token);
      if (leaf_level) {
        std::memcpy(static_cast<void*>((*leaves_)[copy].cells), (*leaves_)[child].cells,
                    sizeof(Leaf::cells));
      } else {
        std::memcpy((*inner_)[copy].children, (*inner_)[child].children,
                    sizeof(Inner::children));
      }
      child = copy;
      (*inner_)[node].children[slot] = child;
    }
    map->path[level + 1] = child;
    node = child;
  }
  map->path_token = map->token;
  map->path_tile_north = tn;
  map->path_tile_east = te;
  map->read_leaf = node;
  map->read_tile_north = tn;
  map->read_tile_east = te;
  return (*leaves_)[node].cells[CellSlot(cell_north, cell_east)];
}

void TerrainMapStore::MaybeCollectGarbage(const std::vector<const TerrainMap*>& live) {
  // Marking costs the live nodes, sweeping the whole pool: collect when the garbage outgrows both.
  const size_t pool = inner_->used + leaves_->used;
  if (allocated_since_gc_ > std::max({live_after_gc_, pool / 4, size_t{1} << 15})) {
    CollectGarbage(live);
  }
}

void TerrainMapStore::CollectGarbage(const std::vector<const TerrainMap*>& live) {
  ++gc_epoch_;
  if (gc_epoch_ == 0) gc_epoch_ = 1;
  size_t marked = 0;
  struct Item {
    uint32_t node;
    int height;  // inner levels below this node; 0 = leaf
  };
  std::vector<Item> stack;
  for (const TerrainMap* map : live) {
    if (map->root == 0) continue;
    stack.push_back({map->root, map->depth});
    while (!stack.empty()) {
      const Item item = stack.back();
      stack.pop_back();
      if (item.height == 0) {
        if (leaves_->mark[item.node] != gc_epoch_) {
          leaves_->mark[item.node] = gc_epoch_;
          ++marked;
        }
        continue;
      }
      if (inner_->mark[item.node] == gc_epoch_) continue;
      inner_->mark[item.node] = gc_epoch_;
      ++marked;
      for (uint32_t child : (*inner_)[item.node].children) {
        if (child != 0) stack.push_back({child, item.height - 1});
      }
    }
  }
  auto sweep = [this](auto& pool) {
    for (uint32_t i = 1; i < pool.used; ++i) {
      if (pool.owner[i] != 0 && pool.mark[i] != gc_epoch_) {
        pool.owner[i] = 0;
        pool.free_list.push_back(i);
      }
    }
  };
  sweep(*inner_);
  sweep(*leaves_);
  live_after_gc_ = marked;
  allocated_since_gc_ = 0;
}

void TerrainMapStore::ForEach(
    const TerrainMap& map,
    const std::function<void(int32_t, int32_t, const TerrainCell&)>& f) const {
  if (map.root == 0) return;
  const int64_t o = Origin(map.depth);
  struct Walker {
    const TerrainMapStore& store;
    const std::function<void(int32_t, int32_t, const TerrainCell&)>& f;
    int64_t origin;
    void Walk(uint32_t node, int height, int64_t un, int64_t ue) const {
      if (height == 0) {
        const Leaf& leaf = (*store.leaves_)[node];
        const int64_t tn = origin + un, te = origin + ue;
        for (int i = 0; i < kCellsPerTile; ++i) {
          if (leaf.cells[i].exists != 0) {
            f(static_cast<int32_t>(tn * kTileSide + i / kTileSide),
              static_cast<int32_t>(te * kTileSide + i % kTileSide), leaf.cells[i]);
          }
        }
        return;
      }
      const Inner& inner = (*store.inner_)[node];
      for (int c = 0; c < kFanout; ++c) {
        if (inner.children[c] != 0) {
          Walk(inner.children[c], height - 1, un * 4 + c / 4, ue * 4 + c % 4);
        }
      }
    }
  };
  Walker{*this, f, o}.Walk(map.root, map.depth, 0, 0);
}

size_t TerrainMapStore::allocated_nodes() const {
  return inner_->allocated() + leaves_->allocated();
}

size_t TerrainMapStore::bytes_reserved() const {
  return inner_->chunks.size() * kChunkSize * sizeof(Inner) +
         leaves_->chunks.size() * kChunkSize * sizeof(Leaf);
}

}  // namespace wheelslam::frontend
