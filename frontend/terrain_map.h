// A particle's grid map of road bank angles (paper Sec. III-C), persistent and copy-on-write:
// copying a map (resampling) shares every node; a write copies only the path to the written tile
// when that path is shared. Cost follows particles x rows, not map size.
//
// Layout: cells of g x g metres are grouped in tiles of 4 x 4 cells; tiles hang off a 16-ary trie
// keyed by the Morton code of the tile coordinates (8 levels, 16 bits per axis: +-32768 tiles).
#pragma once

#include <cstdint>
#include <functional>

namespace wheelslam::frontend {

/// One grid cell. `count == 0` marks an empty slot of a tile.
struct TerrainCell {
  double value = 0.0;            ///< averaged bank angle [rad]
  double entry_heading = 0.0;    ///< heading of the particle when it created the cell [rad]
  double last_visit_time = 0.0;  ///< time of creation or of the last accepted closure here [s]
  int32_t count = 0;             ///< visits
  int32_t first_row = 0;         ///< row that created the cell
};

class TerrainMap {
 public:
  TerrainMap() = default;
  ~TerrainMap();
  /// Shares all nodes with `other` (O(1)).
  TerrainMap(const TerrainMap& other);
  TerrainMap& operator=(const TerrainMap& other);
  TerrainMap(TerrainMap&& other) noexcept;
  TerrainMap& operator=(TerrainMap&& other) noexcept;

  /// The cell, or nullptr when it was never created.
  const TerrainCell* Find(int32_t cell_north, int32_t cell_east) const;
  /// The cell for writing (count == 0 if new); copies shared nodes on the way.
  /// Throws std::out_of_range beyond +-131072 cells on either axis.
  TerrainCell& Mutable(int32_t cell_north, int32_t cell_east);

  /// Calls f(cell_north, cell_east, cell) for every created cell, in trie order.
  void ForEach(const std::function<void(int32_t, int32_t, const TerrainCell&)>& f) const;
  size_t CellCount() const;

  struct Node;

 private:
  void DropCache() const { cache_leaf_ = nullptr; }

  Node* root_ = nullptr;
  // The last tile written: valid while the path to it is exclusively ours.
  mutable Node* cache_leaf_ = nullptr;
  mutable uint32_t cache_key_ = 0;
};

}  // namespace wheelslam::frontend
