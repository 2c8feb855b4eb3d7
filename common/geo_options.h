// The geo anchor of a run or a scenario: `input.origin` (run config) or `origin` (scenario)
// with latitude_deg, longitude_deg (required together), height_m and heading_deg (optional);
// and the KML / GeoJSON files written from it.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/config.h"
#include "common/geodetic.h"
#include "common/geo_export.h"
#include "common/output_set.h"

namespace wheelslam::common {

/// Reads PREFIX.latitude_deg [-90, 90], PREFIX.longitude_deg [-180, 180], PREFIX.height_m
/// [-1000, 10000] (default 0) and PREFIX.heading_deg [-360, 360] (default 0); nullopt when the
/// section is absent. Throws ConfigError naming the key for a missing latitude or longitude, a
/// value out of range, or a section that is not one.
std::optional<common::GeoOrigin> ReadGeoOrigin(common::Config& config, const std::string& prefix);

/// Writes NAME.kml (the tracks and the terrain cells in one document) and NAME.geojson (the
/// tracks) plus, with cells, terrain_map.geojson into `out`.
void WriteGeoFiles(common::OutputSet* out, const std::string& name, const std::string& title,
                   const common::GeoOrigin& origin, const std::vector<common::GeoTrack>& tracks,
                   const std::vector<common::GeoCell>& cells);

/// The colour of a named trajectory in the KML/GeoJSON files (as evaluate.py draws it).
std::string TrackColor(const std::string& name);

}  // namespace wheelslam::common
