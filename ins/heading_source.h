// Heading sources for `alignment.initial_heading_deg: auto`: the vehicle heading at the start
// taken from the input instead of the config. Two sources:
//  - a heading column of the IMU CSV (imu_file.heading_column, e.g. a chassis INS or a
//    magnetometer-derived heading logged with the wheel IMU): its circular mean over the static
//    start;
//  - a position track (alignment.heading_track, e.g. the RTK file of the WID trials): the
//    direction of the first straight, from the track's first position to its first position at
//    least distance_m away, checked to be straight (every point in between within
//    max_deviation_m of that chord). No clock alignment is needed: the chord is the direction
//    the vehicle leaves its static start in, whatever the offset between the two clocks.
#pragma once

#include <string>
#include <vector>

namespace wheelslam::ins {

struct HeadingTrackOptions {
  std::string file;              ///< CSV with a header; empty = no track
  std::string latitude_column;   ///< [deg]; when set (with longitude_column), replaces north/east
  std::string longitude_column;  ///< [deg]
  std::string north_column = "north";  ///< [m]
  std::string east_column = "east";    ///< [m]
  double distance_m = 20.0;            ///< length of the first straight used, (0, 1000]
  double max_deviation_m = 2.0;        ///< sanity: largest distance of a point from the chord, > 0

  /// Throws ConfigError naming the key (prefix + field).
  void Validate(const std::string& prefix) const;
};

struct TrackHeading {
  double heading_rad = 0.0;      ///< of the chord, from north towards east
  double length_m = 0.0;         ///< chord length
  double max_deviation_m = 0.0;  ///< largest distance of a track point from the chord
  long last_line = 0;            ///< the line of the chord's end point
};

/// The heading of the first straight of a position track. Throws DataError naming the file and
/// line (unreadable, bad numbers, column counts, never distance_m from the start, not straight).
TrackHeading HeadingFromTrack(const HeadingTrackOptions& options);

/// Circular mean of angles [rad] over [begin, end).
double CircularMean(const std::vector<double>& angles, size_t begin, size_t end);

}  // namespace wheelslam::ins
