// Real road geometry for simulated scenarios: the LineString of a KML file (for example the
// Wheel-INS GINS ground-truth routes in ../shared/data/routes/) as a local (north, east) polyline.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace wheelslam::simulation {

/// Longitude / latitude [deg] of every `<coordinates>` tuple of the LineStrings of a KML file, in
/// file order (concatenated; <Point> placemarks are ignored). Throws common::ConfigError naming the file (and the tuple) if
/// it cannot be read, holds no coordinates or a tuple is malformed.
std::vector<Eigen::Vector2d> ReadKmlLonLat(const std::string& path);

/// The route as a polyline in metres, north and east of its first point (a local tangent plane on
/// the WGS-84 ellipsoid: exact to millimetres over the few kilometres of a route), thinned so
/// that consecutive points are at least `spacing_m` apart (recorded tracks hold centimetre steps
/// and standstill jitter, which a road polyline must not). The last point is kept unless it lies
/// within `spacing_m` of the one before, which then takes its place.
std::vector<Eigen::Vector2d> KmlPolyline(const std::string& path, double spacing_m);

}  // namespace wheelslam::simulation
