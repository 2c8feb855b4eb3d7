#include "frontend/terrain_map.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>

#include "common/huge_pages.h"

namespace wheelslam::frontend {
namespace {

constexpr int kTileBits = 2;  // 4 x 4 cells per tile
constexpr int kTileSide = 1 << kTileBits;
constexpr int kCellsPerTile = kTileSide * kTileSide;
constexpr int kFanout = 16;   // 4 x 4 children per inner node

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

// Nodes live in arenas, one per worker thread, so that threads allocate without locks; an index
// is (arena << kArenaShift) | slot, and slot 0 of every arena is unused (index 0 is "null").
// Within an arena, nodes come in chunks of 2 MiB that never move, each mapped on its own and
// marked for transparent huge pages: a page fault costs microseconds (tens of them in a virtual
// machine), and a map store of hundreds of MiB would otherwise take one per 4 KiB. The owner
// token (0: free) and the collector's mark sit in dense arrays beside the chunk, so that a sweep
// reads 8 bytes a node.
constexpr int kArenaShift = 28;
constexpr uint32_t kSlotMask = (1u << kArenaShift) - 1;
constexpr size_t kHugePage = common::kHugePageBytes;

constexpr uint32_t Log2(size_t x) { return x <= 1 ? 0 : 1 + Log2(x / 2); }

template <class T>
struct TerrainMapStore::Pool {
  static_assert((sizeof(T) & (sizeof(T) - 1)) == 0, "nodes must tile a 2 MiB chunk exactly");
  static constexpr uint32_t kChunkBits = Log2(kHugePage / sizeof(T));
  static constexpr uint32_t kChunkSize = 1u << kChunkBits;
  static constexpr size_t kChunksPerArena = size_t{1} << (kArenaShift - kChunkBits);
  struct Chunk {
    T* nodes;  ///< kChunkSize nodes in one 2 MiB mapping
    uint32_t* owner;
    uint32_t* mark;
  };
  struct alignas(64) Arena {  // a cache line apart from the other threads' arenas
    // A fixed directory, never reallocated: other threads read this arena's nodes while its own
    // thread adds chunks. Left uninitialised, it costs memory only as far as it is used.
    std::unique_ptr<Chunk[]> chunks{new Chunk[kChunksPerArena]};
    size_t chunk_count = 0;
    uint32_t used = 1;
    std::vector<uint32_t> free_list;
    size_t allocated_since_gc = 0;
    Arena() = default;
    Arena(const Arena&) = delete;
    Arena& operator=(const Arena&) = delete;
    ~Arena() {
      for (size_t c = 0; c < chunk_count; ++c) {
        common::UnmapHugePageBlock(chunks[c].nodes);
        delete[] chunks[c].owner;
        delete[] chunks[c].mark;
      }
    }
  };
  std::unique_ptr<Arena> arenas[TerrainMapStore::kMaxArenas];

  Pool() { arenas[0] = std::make_unique<Arena>(); }
  void EnsureArenas(int n) {
    for (int a = 0; a < n; ++a) {
      if (!arenas[a]) arenas[a] = std::make_unique<Arena>();
    }
  }
  Chunk& ChunkOf(uint32_t index) const {
    return arenas[index >> kArenaShift]->chunks[(index & kSlotMask) >> kChunkBits];
  }
  T& operator[](uint32_t index) const { return ChunkOf(index).nodes[index & (kChunkSize - 1)]; }
  uint32_t& Owner(uint32_t index) const { return ChunkOf(index).owner[index & (kChunkSize - 1)]; }
  uint32_t& Mark(uint32_t index) const { return ChunkOf(index).mark[index & (kChunkSize - 1)]; }

  static void AddChunk(Arena* arena) {
    // Owner and mark are written when a node is handed out: left uninitialised, their pages too
    // are touched only as the chunk fills.
    std::unique_ptr<uint32_t[]> owner(new uint32_t[kChunkSize]), mark(new uint32_t[kChunkSize]);
    Chunk& chunk = arena->chunks[arena->chunk_count];
    chunk.nodes = static_cast<T*>(common::MapHugePageBlock());
    chunk.owner = owner.release();
    chunk.mark = mark.release();
    ++arena->chunk_count;
  }

  uint32_t Allocate(int arena_index) {
    Arena& arena = *arenas[arena_index];
    ++arena.allocated_since_gc;
    const uint32_t base = static_cast<uint32_t>(arena_index) << kArenaShift;
    if (!arena.free_list.empty()) {
      const uint32_t slot = arena.free_list.back();
      arena.free_list.pop_back();
      return base | slot;
    }
    if (arena.used >= (arena.chunk_count << kChunkBits)) {
      if (arena.chunk_count >= kChunksPerArena) {
        throw std::length_error("terrain map store: an arena is full (2^28 nodes)");
      }
      AddChunk(&arena);
    }
    return base | arena.used++;
  }
  size_t allocated() const {
    size_t n = 0;
    for (const auto& arena : arenas) {
      if (arena) n += arena->used - 1 - arena->free_list.size();
    }
    return n;
  }
  size_t pool_size() const {
    size_t n = 0;
    for (const auto& arena : arenas) {
      if (arena) n += arena->used;
    }
    return n;
  }
  size_t allocated_since_gc() const {
    size_t n = 0;
    for (const auto& arena : arenas) {
      if (arena) n += arena->allocated_since_gc;
    }
    return n;
  }
  size_t bytes() const {
    size_t n = 0;
    for (const auto& arena : arenas) {
      if (arena) {
        n += arena->chunk_count * (kHugePage + 2 * kChunkSize * sizeof(uint32_t)) +
             kChunksPerArena * sizeof(Chunk);
      }
    }
    return n;
  }
  void Sweep(uint32_t epoch) {
    for (int a = 0; a < TerrainMapStore::kMaxArenas; ++a) {
      if (!arenas[a]) continue;
      Arena& arena = *arenas[a];
      const uint32_t base = static_cast<uint32_t>(a) << kArenaShift;
      // The free list is rebuilt from the highest slot down, so the lowest come out first.
      arena.free_list.clear();
      for (uint32_t slot = arena.used - 1; slot >= 1; --slot) {
        uint32_t& owner = Owner(base | slot);
        if (owner != 0 && Mark(base | slot) != epoch) owner = 0;
        if (owner == 0) arena.free_list.push_back(slot);
      }
      arena.allocated_since_gc = 0;
    }
  }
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

uint32_t TerrainMapStore::NewInner(uint32_t owner, int arena) {
  const uint32_t index = inner_->Allocate(arena);
  Inner& node = (*inner_)[index];
  std::memset(node.children, 0, sizeof node.children);
  inner_->Owner(index) = owner;
  inner_->Mark(index) = 0;
  return index;
}

uint32_t TerrainMapStore::NewLeaf(uint32_t owner, int arena, const Leaf* copy_of) {
  const uint32_t index = leaves_->Allocate(arena);
  Leaf& leaf = (*leaves_)[index];
  if (copy_of != nullptr) {
    std::memcpy(static_cast<void*>(leaf.cells), copy_of->cells, sizeof(Leaf::cells));
  } else {
    std::memset(static_cast<void*>(leaf.cells), 0, sizeof(Leaf::cells));  // all cells absent
  }
  leaves_->Owner(index) = owner;
  leaves_->Mark(index) = 0;
  return index;
}

void TerrainMapStore::Grow(TerrainMap* map, int64_t tile_north, int64_t tile_east, int arena) {
  for (;;) {
    const int64_t o = Origin(map->depth), s = Span(map->depth);
    if (tile_north >= o && tile_north < o + s && tile_east >= o && tile_east < o + s) return;
    if (map->depth >= TerrainMap::kMaxDepth) {
      throw std::out_of_range("terrain map: tile (" + std::to_string(tile_north) + ", " +
                              std::to_string(tile_east) + ") is beyond the map's range");
    }
    const uint32_t root = NewInner(map->token, arena);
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
    return cell.exists() ? &cell : nullptr;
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
  return cell.exists() ? &cell : nullptr;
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

TerrainCell& TerrainMapStore::Mutable(TerrainMap* map, int32_t cell_north, int32_t cell_east,
                                      int arena) {
  const int64_t tn = cell_north >> kTileBits, te = cell_east >> kTileBits;
  if (map->root == 0) {
    map->root = NewInner(map->token, arena);
    map->depth = 1;
    map->path_token = 0;
  }
  const int d0 = map->depth;
  if (tn < Origin(d0) || tn >= Origin(d0) + Span(d0) || te < Origin(d0) ||
      te >= Origin(d0) + Span(d0)) {
    Grow(map, tn, te, arena);
  }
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
    if (inner_->Owner(map->root) != map->token) {  // shared root: copy it first
      const uint32_t copy = NewInner(map->token, arena);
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
      child = leaf_level ? NewLeaf(map->token, arena, nullptr) : NewInner(map->token, arena);
      (*inner_)[node].children[slot] = child;
    } else if ((leaf_level ? leaves_->Owner(child) : inner_->Owner(child)) != map->token) {
      const uint32_t copy = leaf_level ? NewLeaf(map->token, arena, &(*leaves_)[child])
                                       : NewInner(map->token, arena);
      if (!leaf_level) {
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
  const size_t pool = inner_->pool_size() + leaves_->pool_size();
  const size_t since = inner_->allocated_since_gc() + leaves_->allocated_since_gc();
  if (since > std::max({live_after_gc_, pool / 4, size_t{1} << 12})) {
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
        if (leaves_->Mark(item.node) != gc_epoch_) {
          leaves_->Mark(item.node) = gc_epoch_;
          ++marked;
        }
        continue;
      }
      if (inner_->Mark(item.node) == gc_epoch_) continue;
      inner_->Mark(item.node) = gc_epoch_;
      ++marked;
      for (uint32_t child : (*inner_)[item.node].children) {
        if (child != 0) stack.push_back({child, item.height - 1});
      }
    }
  }
  inner_->Sweep(gc_epoch_);
  leaves_->Sweep(gc_epoch_);
  live_after_gc_ = marked;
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
          if (leaf.cells[i].exists()) {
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

size_t TerrainMapStore::bytes_reserved() const { return inner_->bytes() + leaves_->bytes(); }

void TerrainMapStore::SetArenas(int arenas) {
  if (arenas < 1 || arenas > kMaxArenas) throw std::invalid_argument("terrain map store: arenas");
  inner_->EnsureArenas(arenas);
  leaves_->EnsureArenas(arenas);
}

}  // namespace wheelslam::frontend
