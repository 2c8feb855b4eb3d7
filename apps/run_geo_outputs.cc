#include "apps/run_geo_outputs.h"

#include "apps/geo_options.h"
#include "common/geo_export.h"

namespace wheelslam::apps {

void WriteRunGeoFiles(common::OutputSet* out, const common::GeoOrigin& origin,
                      const std::vector<std::pair<std::string, const common::Trajectory*>>& tracks,
                      const std::vector<frontend::TerrainCellRecord>& terrain, double cell_size_m) {
  std::vector<common::GeoTrack> geo_tracks;
  for (const auto& [name, trajectory] : tracks) geo_tracks.push_back({name, trajectory, TrackColor(name)});
  std::vector<common::GeoCell> cells;
  cells.reserve(terrain.size());
  for (const frontend::TerrainCellRecord& c : terrain) {
    cells.push_back({c.center_north, c.center_east, cell_size_m, c.bank, c.visits});
  }
  WriteGeoFiles(out, "trajectories", "wheelslam run", origin, geo_tracks, cells);
}

}  // namespace wheelslam::apps
