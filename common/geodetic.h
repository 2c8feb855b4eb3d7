// WGS-84 geodetic coordinates and the local tangent plane of an origin: the local
// north/east(/up) metres of wheelslam's files to latitude, longitude and ellipsoidal height, done
// through ECEF (no degrees-per-metre approximation; exact to the iteration's 1e-12 rad).
#pragma once

#include <Eigen/Core>

namespace wheelslam::common {

/// WGS-84 ellipsoid: semi-major axis [m] and flattening.
constexpr double kWgs84A = 6378137.0;
constexpr double kWgs84F = 1.0 / 298.257223563;

struct Geodetic {
  double latitude_deg = 0.0;   ///< [-90, 90]
  double longitude_deg = 0.0;  ///< (-180, 180]
  double height_m = 0.0;       ///< above the ellipsoid
};

/// Where a run's local frame sits on the earth (config input.origin, scenario origin).
struct GeoOrigin {
  double latitude_deg = 0.0;   ///< of the local frame's origin, [-90, 90]
  double longitude_deg = 0.0;  ///< [-180, 180]
  double height_m = 0.0;       ///< ellipsoidal height of the origin [m]
  /// Direction of the local frame's north axis, clockwise from true north [deg]; 0 when the
  /// local north is true north (the DR's initial heading is absolute).
  double heading_deg = 0.0;
};

Eigen::Vector3d GeodeticToEcef(const Geodetic& g);
/// Iterative (latitude to 1e-12 rad, at most 20 steps); valid anywhere outside the earth's core.
Geodetic EcefToGeodetic(const Eigen::Vector3d& ecef);

/// The east-north-up tangent plane at an origin, with the origin's heading rotation of the
/// local frame: local (north, east) -> ENU east = n sin(a) + e cos(a), north = n cos(a) - e sin(a)
/// for a = heading_deg; then ENU -> ECEF -> geodetic.
class LocalTangentPlane {
 public:
  explicit LocalTangentPlane(const GeoOrigin& origin);
  /// A point given in ENU metres of the tangent plane (no heading rotation).
  Geodetic FromEnu(double east_m, double north_m, double up_m = 0.0) const;
  /// A point of wheelslam's local frame (north, east [m], on the plane).
  Geodetic FromLocal(double north_m, double east_m) const;
  /// ENU metres of a geodetic point.
  Eigen::Vector3d ToEnu(const Geodetic& g) const;
  /// The local frame's (north, east) [m] of a geodetic point (FromLocal's inverse on the plane).
  Eigen::Vector2d ToLocal(const Geodetic& g) const;

 private:
  GeoOrigin origin_;
  Eigen::Vector3d origin_ecef_;
  Eigen::Matrix3d R_ecef_enu_;  ///< columns: east, north, up in ECEF
  double cos_heading_, sin_heading_;
};

}  // namespace wheelslam::common
