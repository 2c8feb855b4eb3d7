#include "common/geo_options.h"

#include <cmath>

#include "common/trajectory_io.h"

namespace wheelslam::common {

std::optional<common::GeoOrigin> ReadGeoOrigin(common::Config& config, const std::string& prefix) {
  if (!config.Has(prefix)) return std::nullopt;
  if (config.SectionKeys(prefix).empty()) {
    config.Fail(prefix, "expected a section with latitude_deg and longitude_deg (and optionally "
                        "height_m, heading_deg)");
  }
  for (const char* required : {"latitude_deg", "longitude_deg"}) {
    if (!config.Has(prefix + "." + required)) {
      config.Fail(prefix + "." + required,
                  "missing: an origin needs latitude_deg and longitude_deg (WGS-84 degrees)");
    }
  }
  common::GeoOrigin o;
  const auto read = [&](const char* key, double fallback, double low, double high, const char* unit) {
    const std::string full = prefix + "." + key;
    const double v = config.GetDouble(full, fallback);
    if (!(v >= low && v <= high)) {
      config.Fail(full, common::Format("%g %s must be in [%g, %g]", v, unit, low, high));
    }
    return v;
  };
  o.latitude_deg = read("latitude_deg", 0.0, -90.0, 90.0, "deg");
  o.longitude_deg = read("longitude_deg", 0.0, -180.0, 180.0, "deg");
  o.height_m = read("height_m", 0.0, -1000.0, 10000.0, "m");
  o.heading_deg = read("heading_deg", 0.0, -360.0, 360.0, "deg");
  return o;
}

std::string TrackColor(const std::string& name) {
  if (name == "dr") return "d62728";
  if (name == "filter") return "1f77b4";
  if (name == "best") return "ff7f0e";
  if (name == "smoothed") return "2ca02c";
  return "000000";  // ground truth
}

void WriteGeoFiles(common::OutputSet* out, const std::string& name, const std::string& title,
                   const common::GeoOrigin& origin, const std::vector<common::GeoTrack>& tracks,
                   const std::vector<common::GeoCell>& cells) {
  out->Write(name + ".kml", common::KmlDocument(title, origin, tracks, cells));
  out->Write(name + ".geojson", common::GeoJsonTracks(origin, tracks));
  if (!cells.empty()) out->Write("terrain_map.geojson", common::GeoJsonCells(origin, cells));
}

}  // namespace wheelslam::common
