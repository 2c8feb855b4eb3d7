#include "common/geodetic.h"

#include <cmath>

#include "common/angles.h"

namespace wheelslam::common {
namespace {

constexpr double kE2 = kWgs84F * (2.0 - kWgs84F);  // first eccentricity squared

}  // namespace

Eigen::Vector3d GeodeticToEcef(const Geodetic& g) {
  const double lat = DegToRad(g.latitude_deg);
  const double lon = DegToRad(g.longitude_deg);
  const double s = std::sin(lat);
  const double n = kWgs84A / std::sqrt(1.0 - kE2 * s * s);  // prime vertical radius
  return {(n + g.height_m) * std::cos(lat) * std::cos(lon),
          (n + g.height_m) * std::cos(lat) * std::sin(lon), (n * (1.0 - kE2) + g.height_m) * s};
}

Geodetic EcefToGeodetic(const Eigen::Vector3d& ecef) {
  const double x = ecef.x(), y = ecef.y(), z = ecef.z();
  const double p = std::hypot(x, y);
  double lat = std::atan2(z, p * (1.0 - kE2));
  for (int i = 0; i < 20; ++i) {
    const double s = std::sin(lat);
    const double n = kWgs84A / std::sqrt(1.0 - kE2 * s * s);
    const double next = std::atan2(z + kE2 * n * s, p);
    const bool done = std::abs(next - lat) < 1e-12;
    lat = next;
    if (done) break;
  }
  const double s = std::sin(lat), c = std::cos(lat);
  // Height by projection on the normal (robust at the poles, where p / cos(lat) is not).
  const double height = p * c + z * s - kWgs84A * std::sqrt(1.0 - kE2 * s * s);
  return {RadToDeg(lat), RadToDeg(std::atan2(y, x)), height};
}

LocalTangentPlane::LocalTangentPlane(const GeoOrigin& origin)
    : origin_(origin),
      origin_ecef_(GeodeticToEcef({origin.latitude_deg, origin.longitude_deg, origin.height_m})),
      cos_heading_(std::cos(DegToRad(origin.heading_deg))),
      sin_heading_(std::sin(DegToRad(origin.heading_deg))) {
  const double lat = DegToRad(origin.latitude_deg), lon = DegToRad(origin.longitude_deg);
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  R_ecef_enu_.col(0) << -so, co, 0.0;                // east
  R_ecef_enu_.col(1) << -sl * co, -sl * so, cl;      // north
  R_ecef_enu_.col(2) << cl * co, cl * so, sl;        // up
}

Geodetic LocalTangentPlane::FromEnu(double east_m, double north_m, double up_m) const {
  return EcefToGeodetic(origin_ecef_ + R_ecef_enu_ * Eigen::Vector3d(east_m, north_m, up_m));
}

Geodetic LocalTangentPlane::FromLocal(double north_m, double east_m) const {
  return FromEnu(north_m * sin_heading_ + east_m * cos_heading_,
                 north_m * cos_heading_ - east_m * sin_heading_);
}

Eigen::Vector3d LocalTangentPlane::ToEnu(const Geodetic& g) const {
  return R_ecef_enu_.transpose() * (GeodeticToEcef(g) - origin_ecef_);
}

Eigen::Vector2d LocalTangentPlane::ToLocal(const Geodetic& g) const {
  const Eigen::Vector3d enu = ToEnu(g);
  // east = n sin(a) + e cos(a), north = n cos(a) - e sin(a), solved for (n, e).
  return {enu.y() * cos_heading_ + enu.x() * sin_heading_,
          -enu.y() * sin_heading_ + enu.x() * cos_heading_};
}

}  // namespace wheelslam::common
