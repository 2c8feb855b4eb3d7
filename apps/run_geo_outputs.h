// `wheelslam run`'s geo outputs when input.origin is set: trajectories.kml (every trajectory and
// the terrain map coloured by bank), trajectories.geojson and terrain_map.geojson.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "common/geodetic.h"
#include "common/output_set.h"
#include "common/trajectory_io.h"
#include "frontend/particle_filter.h"

namespace wheelslam::apps {

void WriteRunGeoFiles(common::OutputSet* out, const common::GeoOrigin& origin,
                      const std::vector<std::pair<std::string, const common::Trajectory*>>& tracks,
                      const std::vector<frontend::TerrainCellRecord>& terrain, double cell_size_m);

}  // namespace wheelslam::apps
