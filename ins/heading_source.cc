#include "ins/heading_source.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"
#include "ins/csv_fields.h"
#include "common/trajectory_io.h"

namespace wheelslam::ins {
namespace {

using common::ConfigError;
using common::DataError;

constexpr double kEarthRadius = 6378137.0;  // [m], WGS-84 equatorial

}  // namespace

void HeadingTrackOptions::Validate(const std::string& prefix) const {
  const auto fail = [&](const std::string& key, const std::string& rule) {
    throw ConfigError("key " + prefix + key + ": " + rule);
  };
  if (latitude_column.empty() != longitude_column.empty()) {
    fail("latitude_column", "latitude_column and longitude_column go together");
  }
  if (latitude_column.empty() && (north_column.empty() || east_column.empty())) {
    fail("north_column", "needs north_column and east_column, or latitude/longitude columns");
  }
  if (!(distance_m > 0.0 && distance_m <= 1000.0)) fail("distance_m", "must be in (0, 1000]");
  if (!(max_deviation_m > 0.0)) fail("max_deviation_m", "must be > 0");
}

TrackHeading HeadingFromTrack(const HeadingTrackOptions& o) {
  const std::string& path = o.file;
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open the heading track (alignment.heading_track.file)");
  std::string line;
  long line_no = 0;
  const std::vector<std::string> header = ReadCsvHeader(in, &line_no);
  if (header.empty()) throw DataError(path + ": no header line (expected named columns)");
  const bool latlon = !o.latitude_column.empty();
  const auto column = [&](const std::string& name, const char* key) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    throw DataError(path + ": line " + std::to_string(line_no) + ": no column '" + name +
                    "' (alignment.heading_track." + key + ") in the header");
  };
  const size_t ia = latlon ? column(o.latitude_column, "latitude_column")
                           : column(o.north_column, "north_column");
  const size_t ib = latlon ? column(o.longitude_column, "longitude_column")
                           : column(o.east_column, "east_column");
  std::vector<double> north, east;
  std::vector<long> lines;
  double lat0 = 0.0, lon0 = 0.0, cos_lat0 = 1.0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = TrimBlanks(line);
    if (t.empty()) continue;
    const std::vector<std::string> fields = SplitComma(t);
    if (fields.size() != header.size()) {
      throw DataError(path + ": line " + std::to_string(line_no) + ": " +
                      std::to_string(fields.size()) + " columns, the header has " +
                      std::to_string(header.size()));
    }
    double v[2];
    const size_t idx[2] = {ia, ib};
    for (int k = 0; k < 2; ++k) {
      const std::string& f = fields[idx[k]];
      char* end = nullptr;
      v[k] = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(v[k])) {
        throw DataError(path + ": line " + std::to_string(line_no) + ": column '" +
                        header[idx[k]] + "': not a finite number: '" + f + "'");
      }
    }
    if (latlon) {
      if (std::abs(v[0]) > 90.0 || std::abs(v[1]) > 180.0) {
        throw DataError(path + ": line " + std::to_string(line_no) +
                        ": latitude / longitude out of range");
      }
      if (lines.empty()) {
        lat0 = v[0];
        lon0 = v[1];
        cos_lat0 = std::cos(common::DegToRad(lat0));
      }
      north.push_back(common::DegToRad(v[0] - lat0) * kEarthRadius);
      east.push_back(common::DegToRad(v[1] - lon0) * kEarthRadius * cos_lat0);
    } else {
      north.push_back(v[0]);
      east.push_back(v[1]);
    }
    lines.push_back(line_no);
    const double dn = north.back() - north.front(), de = east.back() - east.front();
    if (std::hypot(dn, de) < o.distance_m) continue;
    // The chord from the first position to this one; every point in between near it.
    TrackHeading h;
    h.heading_rad = std::atan2(de, dn);
    h.length_m = std::hypot(dn, de);
    h.last_line = line_no;
    const double un = dn / h.length_m, ue = de / h.length_m;
    for (size_t i = 0; i < north.size(); ++i) {
      const double pn = north[i] - north.front(), pe = east[i] - east.front();
      const double off = std::abs(pn * ue - pe * un);
      if (off > h.max_deviation_m) h.max_deviation_m = off;
      if (off > o.max_deviation_m) {
        throw DataError(path + ": line " + std::to_string(lines[i]) + ": the first " +
                        common::Format("%.1f m of the heading track are not straight (a point "
                                       "%.2f m off the chord; alignment.heading_track."
                                       "max_deviation_m %.2f)",
                                       o.distance_m, off, o.max_deviation_m));
      }
    }
    return h;
  }
  throw DataError(path + ": the heading track never gets " +
                  common::Format("%.1f m", o.distance_m) +
                  " from its first position (alignment.heading_track.distance_m)");
}

double CircularMean(const std::vector<double>& angles, size_t begin, size_t end) {
  double s = 0.0, c = 0.0;
  for (size_t i = begin; i < end; ++i) {
    s += std::sin(angles[i]);
    c += std::cos(angles[i]);
  }
  return std::atan2(s, c);
}

}  // namespace wheelslam::ins
