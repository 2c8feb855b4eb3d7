// Particles' grid maps of road bank angles (paper Sec. III-C), persistent and copy-on-write.
//
// All maps of one filter live in one TerrainMapStore. A map is a small handle (root, depth, token);
// copying it for a resampled particle is O(1) and shares every node. Cells are grouped in tiles of
// 4 x 4 cells hanging off a 16-ary trie over the tile coordinates, whose root grows upwards as the
// map's extent grows (depth ~ log4 of the extent, 4 levels for a few km). Each node is tagged with
// the token of the one map that may write it in place; a write through a node with another tag
// copies the path to the tile first (path copying). Resampling hands a parent's token to its child
// when the parent is drawn once, and fresh tokens otherwise, which freezes the shared nodes.
// Unreachable nodes are reclaimed by mark and sweep from the live maps. Cost follows particles x
// rows, not the size of the map.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace wheelslam::frontend {

/// What the filter's decisions read of a grid cell. The averaged bank value and the visit count
/// never feed a decision, so the filter does not store them per particle: the terrain-map output
/// of a lineage is re-traced (ParticleFilter::ReplayLineage). The time of the last visit is kept
/// as its row (the caller holds the rows' times), which makes a cell 16 bytes and a tile of 16
/// cells four cache lines. A plain aggregate: all-zero bytes are an empty slot.
struct TerrainCell {
  double entry_heading;  ///< heading of the particle when it created the cell [rad]
  int32_t first_row;     ///< row that created the cell
  int32_t last_visit;    ///< 1 + the row of creation or of the last accepted closure; 0: empty

  bool exists() const { return last_visit != 0; }
  int last_visit_row() const { return last_visit - 1; }
  void SetLastVisitRow(int row) { last_visit = row + 1; }
};
static_assert(sizeof(TerrainCell) == 16, "a tile of 16 cells should span four cache lines");

/// A map handle. Only the store reads or changes its fields.
struct TerrainMap {
  uint32_t root = 0;  ///< node index, 0 = empty map
  int depth = 0;      ///< inner levels above the tiles
  uint32_t token = 0;
  // The path (node per level, root first) to the last tile this map wrote, all nodes tagged with
  // `token`: valid while path_token == token.
  static constexpr int kMaxDepth = 15;
  uint32_t path[kMaxDepth + 1] = {};
  int64_t path_tile_north = 0;
  int64_t path_tile_east = 0;
  uint32_t path_token = 0;
  // The tile read last (its leaf stays reachable from this map until the map writes that tile,
  // which updates it).
  int64_t read_tile_north = 0;
  int64_t read_tile_east = 0;
  uint32_t read_leaf = 0;  ///< 0: none
};

class TerrainMapStore {
 public:
  TerrainMapStore();
  ~TerrainMapStore();
  TerrainMapStore(const TerrainMapStore&) = delete;
  TerrainMapStore& operator=(const TerrainMapStore&) = delete;

  /// An empty map with a fresh token.
  TerrainMap NewMap();
  /// A copy sharing every node, with a fresh token: neither copy writes the shared nodes again.
  /// (To hand a map over to a single successor, copy the handle itself.)
  TerrainMap Share(TerrainMap* map);

  /// The cell, or nullptr when it was never created.
  const TerrainCell* Find(TerrainMap* map, int32_t cell_north, int32_t cell_east) const;
  /// Hints the processor to fetch what Find(map, cell) will read (no effect on results).
  void Prefetch(const TerrainMap& map, int32_t cell_north, int32_t cell_east) const;
  /// The cell for writing (exists == 0 if new), copying the path when it is not the map's own.
  /// Nodes are allocated from `arena` (one per thread: threads may write different maps at once).
  TerrainCell& Mutable(TerrainMap* map, int32_t cell_north, int32_t cell_east, int arena = 0);
  /// Prepares arenas 0..arenas-1 (before threads use them); at most kMaxArenas.
  static constexpr int kMaxArenas = 4;
  void SetArenas(int arenas);

  /// Frees every node that no map in `live` reaches. Cheap to call often: it runs only when the
  /// nodes allocated since the last collection outnumber the nodes alive after it.
  void MaybeCollectGarbage(const std::vector<const TerrainMap*>& live);
  void CollectGarbage(const std::vector<const TerrainMap*>& live);

  /// Calls f(cell_north, cell_east, cell) for every created cell of `map`.
  void ForEach(const TerrainMap& map,
               const std::function<void(int32_t, int32_t, const TerrainCell&)>& f) const;

  size_t allocated_nodes() const;
  size_t bytes_reserved() const;

  struct Inner;
  struct Leaf;

 private:
  template <class T>
  struct Pool;

  uint32_t NewInner(uint32_t owner, int arena);
  /// A tile of absent cells, or a copy of `copy_of`.
  uint32_t NewLeaf(uint32_t owner, int arena, const Leaf* copy_of);
  void Grow(TerrainMap* map, int64_t tile_north, int64_t tile_east, int arena);

  std::unique_ptr<Pool<Inner>> inner_;
  std::unique_ptr<Pool<Leaf>> leaves_;
  uint32_t next_token_ = 1;
  size_t live_after_gc_ = 0;
  uint32_t gc_epoch_ = 0;
};

}  // namespace wheelslam::frontend
