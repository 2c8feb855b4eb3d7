// Trajectories and the terrain map on the earth: KML 2.2 (Google Earth) and GeoJSON (RFC 7946,
// QGIS) documents of wheelslam's local north/east coordinates placed at a GeoOrigin.
// Coordinates in both are longitude,latitude[,height] in WGS-84 degrees (9 decimals, 0.1 mm)
// and metres above the ellipsoid on the local tangent plane; KML draws them clamped to the
// ground. The terrain cells are squares coloured by bank angle (blue left-low ... white level ...
// red right-low, symmetric about 0 up to the 98th percentile of |bank|, at least 0.5 deg).
#pragma once

#include <string>
#include <vector>

#include "common/geodetic.h"
#include "common/trajectory_io.h"

namespace wheelslam::common {

struct GeoTrack {
  std::string name;                ///< e.g. "filter"
  const Trajectory* trajectory;    ///< local north/east poses
  std::string color_rgb = "0000ff";  ///< "rrggbb"
};

struct GeoCell {
  double center_north = 0.0;  ///< [m]
  double center_east = 0.0;   ///< [m]
  double size_m = 1.0;        ///< side of the square cell
  double bank_rad = 0.0;
  int visits = 0;
};

/// The bank angle [rad] the colour scale saturates at for these cells (see above).
double BankColorLimit(const std::vector<GeoCell>& cells);
/// "rrggbb" of a bank angle on the scale with saturation `limit_rad`.
std::string BankColorRgb(double bank_rad, double limit_rad);

/// One KML document: a folder of LineStrings (one per track) and, when `cells` is not empty, a
/// folder of the terrain map's cells as Polygons coloured by bank.
std::string KmlDocument(const std::string& title, const GeoOrigin& origin,
                        const std::vector<GeoTrack>& tracks, const std::vector<GeoCell>& cells);

/// A FeatureCollection of LineStrings, one per track (properties: name, poses, start/end time).
std::string GeoJsonTracks(const GeoOrigin& origin, const std::vector<GeoTrack>& tracks);

/// A FeatureCollection of Polygons, one per cell (properties: bank_rad, bank_deg, visits, and
/// the simplestyle `fill`, `fill-opacity`, `stroke-width`).
std::string GeoJsonCells(const GeoOrigin& origin, const std::vector<GeoCell>& cells);

}  // namespace wheelslam::common
