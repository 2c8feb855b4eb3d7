// Local tangent plane <-> WGS-84 against published values (MATLAB's Mapping Toolbox outcomes as
// quoted by pymap3d's tests), the ellipsoid's own points, round trips, and the KML / GeoJSON
// writers' coordinates.
#include "common/geodetic.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/angles.h"
#include "common/geo_export.h"

namespace wheelslam::common {
namespace {

TEST(GeodeticTest, EllipsoidPoints) {
  const Eigen::Vector3d equator = GeodeticToEcef({0.0, 0.0, 0.0});
  EXPECT_NEAR(equator.x(), 6378137.0, 1e-9);
  EXPECT_NEAR(equator.y(), 0.0, 1e-9);
  const Eigen::Vector3d pole = GeodeticToEcef({90.0, 0.0, 0.0});
  EXPECT_NEAR(pole.z(), 6356752.314245179, 1e-6);  // b = a (1 - f)
  EXPECT_NEAR(pole.head<2>().norm(), 0.0, 1e-6);
  const Geodetic back = EcefToGeodetic({0.0, 0.0, 6356752.314245179 + 100.0});
  EXPECT_NEAR(back.latitude_deg, 90.0, 1e-12);
  EXPECT_NEAR(back.height_m, 100.0, 1e-6);
}

TEST(GeodeticTest, MatlabReferenceValues) {
  // geodetic2ecef(42, -82, 200) = (660.6753e3, -4700.9487e3, 4245.738e3) (to the digits given).
  const Eigen::Vector3d ecef = GeodeticToEcef({42.0, -82.0, 200.0});
  EXPECT_NEAR(ecef.x(), 660.6753e3, 0.05);
  EXPECT_NEAR(ecef.y(), -4700.9487e3, 0.05);
  EXPECT_NEAR(ecef.z(), 4245.738e3, 0.5);
  // ENU (186.277521, 286.842228, 939.692621) at (42, -82, 200): ECEF (660930.192761,
  // -4701424.222957, 4246579.604633) and geodetic (42.002582, -81.997752, 1139.701800).
  const LocalTangentPlane plane({42.0, -82.0, 200.0, 0.0});
  const Geodetic g = plane.FromEnu(186.277521, 286.842228, 939.692621);
  EXPECT_NEAR(g.latitude_deg, 42.002582, 5e-7);
  EXPECT_NEAR(g.longitude_deg, -81.997752, 5e-7);
  EXPECT_NEAR(g.height_m, 1139.7018, 1e-3);
  const Eigen::Vector3d p = GeodeticToEcef(g);
  EXPECT_NEAR(p.x(), 660930.192761, 1e-3);
  EXPECT_NEAR(p.y(), -4701424.222957, 1e-3);
  EXPECT_NEAR(p.z(), 4246579.604633, 1e-3);
  const Eigen::Vector3d enu = plane.ToEnu(g);
  EXPECT_NEAR(enu.x(), 186.277521, 1e-6);
  EXPECT_NEAR(enu.y(), 286.842228, 1e-6);
  EXPECT_NEAR(enu.z(), 939.692621, 1e-6);
}

TEST(GeodeticTest, RoundTripsAndTheCurvatureAFlatConversionMisses) {
  for (double lat : {-89.9, -45.0, 0.0, 30.5, 60.0, 89.9}) {
    for (double lon : {-179.9, -82.0, 0.0, 114.3, 180.0}) {
      for (double h : {-400.0, 0.0, 5000.0}) {
        const Geodetic g = EcefToGeodetic(GeodeticToEcef({lat, lon, h}));
        EXPECT_NEAR(g.latitude_deg, lat, 1e-10);
        EXPECT_NEAR(std::remainder(g.longitude_deg - lon, 360.0), 0.0, 1e-9);
        EXPECT_NEAR(g.height_m, h, 1e-6);
      }
    }
  }
  // 10 km east on the tangent plane at 45 deg: the point is 7.85 m above the ellipsoid
  // (d^2 / 2R) and its latitude falls by 7.0e-5 deg (7.8 m): a flat conversion keeps 45 deg.
  const LocalTangentPlane plane({45.0, 7.0, 0.0, 0.0});
  const Geodetic east = plane.FromLocal(0.0, 10000.0);
  EXPECT_NEAR(east.height_m, 7.85, 0.05);
  EXPECT_NEAR(east.latitude_deg, 45.0 - 7.05e-5, 0.2e-5);
  // The origin's heading rotates the local frame: local north at 90 deg is true east.
  const LocalTangentPlane turned({45.0, 7.0, 0.0, 90.0});
  const Geodetic a = turned.FromLocal(1000.0, 0.0);
  const Geodetic b = plane.FromLocal(0.0, 1000.0);
  EXPECT_NEAR(a.latitude_deg, b.latitude_deg, 1e-12);
  EXPECT_NEAR(a.longitude_deg, b.longitude_deg, 1e-12);
}

// ToLocal is FromLocal's inverse in a frame turned from true north (to 1e-6 m at 3 km).
TEST(GeodeticTest, ToLocalInvertsFromLocalInATurnedFrame) {
  const LocalTangentPlane plane(GeoOrigin{30.5, 114.3, 20.0, 25.0});
  for (const auto& [n, e] : {std::pair<double, double>{12.0, 5.0}, {-3000.0, 1500.0}, {0.0, 0.0}}) {
    const Eigen::Vector2d back = plane.ToLocal(plane.FromLocal(n, e));
    EXPECT_NEAR(back.x(), n, 1e-6);
    EXPECT_NEAR(back.y(), e, 1e-6);
  }
}

TEST(GeoExportTest, CoordinatesAreLonLatHeight) {
  const GeoOrigin origin{30.5, 114.3, 20.0, 0.0};
  Trajectory t{{0.0, 1.0}, {{0.0, 0.0, 0.0}, {100.0, 50.0, 0.0}}};
  const std::string kml = KmlDocument("test", origin, {{"filter", &t, "1f77b4"}},
                                      {{0.0, 0.0, 1.5, DegToRad(2.0), 3}});
  EXPECT_NE(kml.find("<coordinates>\n114.300000000,30.500000000,20.000\n"), std::string::npos) << kml;
  const std::string json = GeoJsonTracks(origin, {{"filter", &t, "1f77b4"}});
  EXPECT_NE(json.find("\"coordinates\":[[114.300000000,30.500000000,20.000],"), std::string::npos)
      << json;
  const Geodetic second = LocalTangentPlane(origin).FromLocal(100.0, 50.0);
  std::string expected;
  AppendFixed(&expected, second.longitude_deg, 9);
  expected += ',';
  AppendFixed(&expected, second.latitude_deg, 9);
  EXPECT_NE(json.find("[" + expected), std::string::npos) << json;
  EXPECT_NE(kml.find(expected), std::string::npos);
  // Bank colours: level white, the limit's sign red or blue.
  EXPECT_EQ(BankColorRgb(0.0, 0.1), "ffffff");
  EXPECT_EQ(BankColorRgb(0.2, 0.1), "b2182b");
  EXPECT_EQ(BankColorRgb(-0.1, 0.1), "2166ac");
}

}  // namespace
}  // namespace wheelslam::common
