// The copy-on-write map store against a plain model: shared copies never see each other's writes,
// collection keeps every live map intact, and the map grows in every direction.
#include "frontend/terrain_map.h"

#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"

namespace wheelslam::frontend {
namespace {

using Model = std::map<std::pair<int, int>, int>;  // cell -> first_row

TEST(TerrainMapStoreTest, RandomSharingWritesAndCollectionsMatchModel) {
  common::Rng rng(99);
  TerrainMapStore store;
  store.SetArenas(2);
  const int kMaps = 12;
  std::vector<TerrainMap> maps(kMaps);
  std::vector<Model> models(kMaps);
  for (TerrainMap& m : maps) m = store.NewMap();
  std::vector<std::pair<int, int>> walkers(kMaps, {0, 0});
  for (int step = 0; step < 40000; ++step) {
    const int k = static_cast<int>(rng.Uniform() * kMaps);
    const double op = rng.Uniform();
    auto& [cn, ce] = walkers[k];
    cn += static_cast<int>(rng.Uniform() * 5) - 2;
    ce += static_cast<int>(rng.Uniform() * 5) - 2;
    if (op < 0.5) {  // write (create or overwrite)
      TerrainCell& cell = store.Mutable(&maps[k], cn, ce, step % 2);
      cell.SetLastVisitRow(step);
      cell.first_row = step;
      models[k][{cn, ce}] = step;
    } else if (op < 0.9) {  // read
      const TerrainCell* cell = store.Find(&maps[k], cn, ce);
      const auto it = models[k].find({cn, ce});
      ASSERT_EQ(cell != nullptr, it != models[k].end()) << step;
      if (cell) {
        ASSERT_EQ(cell->first_row, it->second) << step;
      }
    } else if (op < 0.97) {  // resample-like copy: map j becomes a shared copy of map k
      const int j = static_cast<int>(rng.Uniform() * kMaps);
      if (j == k) continue;
      maps[j] = store.Share(&maps[k]);
      models[j] = models[k];
      walkers[j] = walkers[k];
    } else {  // jump far away (growth of the root)
      cn = static_cast<int>((rng.Uniform() - 0.5) * 20000);
      ce = static_cast<int>((rng.Uniform() - 0.5) * 20000);
    }
    if (step % 997 == 0) {
      std::vector<const TerrainMap*> live;
      for (const TerrainMap& m : maps) live.push_back(&m);
      store.CollectGarbage(live);
    }
  }
  for (int k = 0; k < kMaps; ++k) {
    Model seen;
    store.ForEach(maps[k], [&](int32_t cn, int32_t ce, const TerrainCell& cell) {
      seen[{cn, ce}] = cell.first_row;
    });
    EXPECT_EQ(seen, models[k]) << "map " << k;
  }
}

TEST(TerrainMapStoreTest, CollectionFreesWhatNoMapReaches) {
  TerrainMapStore store;
  TerrainMap a = store.NewMap();
  for (int i = 0; i < 2000; ++i) store.Mutable(&a, i, i).SetLastVisitRow(i);
  const size_t used = store.allocated_nodes();
  EXPECT_GT(used, 500u);
  TerrainMap b = store.NewMap();
  store.Mutable(&b, 1, 1).SetLastVisitRow(1);
  store.CollectGarbage({&b});
  EXPECT_LT(store.allocated_nodes(), 20u);
  EXPECT_NE(store.Find(&b, 1, 1), nullptr);
}

}  // namespace
}  // namespace wheelslam::frontend
