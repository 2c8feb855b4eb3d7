#include "simulation/kml_route.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace wheelslam::simulation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSemiMajor = 6378137.0;            // WGS-84 a [m]
constexpr double kEccentricity2 = 6.69437999014e-3;  // WGS-84 e^2

}  // namespace

std::vector<Eigen::Vector2d> ReadKmlLonLat(const std::string& path) {
  // A regular file of bounded size (not a FIFO, a device or a folder: a scenario names it).
  constexpr std::uintmax_t kMaxBytes = 256u << 20;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw common::ConfigError(path + ": not a regular file (a KML route is read in place; is "
                              "../shared/data/routes/ beside the project?)");
  }
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec || bytes > kMaxBytes) {
    throw common::ConfigError(path + ": a KML route of more than 256 MiB (or of unknown size)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw common::ConfigError(path + ": cannot read the KML route (it is read in place; is "
                              "../shared/data/routes/ beside the project?)");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::vector<Eigen::Vector2d> out;
  // Only LineStrings: route files repeat their points as <Point> placemarks too.
  const std::string line = "<LineString", open = "<coordinates>", close = "</coordinates>";
  for (size_t at = text.find(line); at != std::string::npos; at = text.find(line, at)) {
    at = text.find(open, at);
    if (at == std::string::npos) break;
    const size_t begin = at + open.size();
    const size_t end = text.find(close, begin);
    if (end == std::string::npos) throw common::ConfigError(path + ": unterminated <coordinates>");
    std::istringstream tuples(text.substr(begin, end - begin));
    std::string tuple;
    while (tuples >> tuple) {
      // lon,lat[,height]
      const char* s = tuple.c_str();
      char* stop = nullptr;
      const double lon = std::strtod(s, &stop);
      const bool ok_lon = stop != s && *stop == ',';
      const char* s2 = ok_lon ? stop + 1 : s;
      const double lat = std::strtod(s2, &stop);
      const bool ok = ok_lon && stop != s2 && (*stop == ',' || *stop == '\0') &&
                      std::isfinite(lon) && std::isfinite(lat) && std::abs(lat) <= 90.0 &&
                      std::abs(lon) <= 180.0;
      if (!ok) {
        throw common::ConfigError(path + ": coordinate tuple " + std::to_string(out.size()) +
                                  " is not lon,lat[,height] in degrees");
      }
      out.emplace_back(lon, lat);
    }
    at = end + close.size();
  }
  if (out.size() < 2) throw common::ConfigError(path + ": fewer than 2 <coordinates> points");
  return out;
}

std::vector<Eigen::Vector2d> KmlPolyline(const std::string& path, double spacing_m) {
  const std::vector<Eigen::Vector2d> lonlat = ReadKmlLonLat(path);
  const double lat0 = lonlat[0].y() * kPi / 180.0, lon0 = lonlat[0].x() * kPi / 180.0;
  const double s = std::sin(lat0);
  const double w = std::sqrt(1.0 - kEccentricity2 * s * s);
  const double meridian = kSemiMajor * (1.0 - kEccentricity2) / (w * w * w);  // M
  const double normal = kSemiMajor / w;                                        // N
  std::vector<Eigen::Vector2d> points;
  for (const Eigen::Vector2d& ll : lonlat) {
    const Eigen::Vector2d p((ll.y() * kPi / 180.0 - lat0) * meridian,
                            (ll.x() * kPi / 180.0 - lon0) * normal * std::cos(lat0));
    if (points.empty() || (p - points.back()).norm() >= spacing_m) points.push_back(p);
  }
  const Eigen::Vector2d last(
      (lonlat.back().y() * kPi / 180.0 - lat0) * meridian,
      (lonlat.back().x() * kPi / 180.0 - lon0) * normal * std::cos(lat0));
  if (points.size() >= 2 && (last - points.back()).norm() > 1e-9) points.back() = last;
  if (points.size() >= 3 && (points.back() - points[points.size() - 2]).norm() < spacing_m) {
    points.erase(points.end() - 2);
  }
  if (points.size() < 2) {
    throw common::ConfigError(path + ": the route is shorter than " + std::to_string(spacing_m) +
                              " m");
  }
  return points;
}

}  // namespace wheelslam::simulation
