// Road centre lines (filleted polylines) and the route built on them.
#include <gtest/gtest.h>

#include <cmath>

#include "common/angles.h"
#include "common/error.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "test_scenarios.h"

namespace wheelslam::simulation {
namespace {

RoadOptions Road(std::vector<Eigen::Vector2d> points, double radius, bool closed = false) {
  RoadOptions r;
  r.name = "r";
  r.points = std::move(points);
  r.corner_radius_m = radius;
  r.closed = closed;
  return r;
}

TEST(RoadGeometryTest, StraightRoad) {
  const RoadGeometry g(Road({{0, 0}, {30, 40}}, 10));
  EXPECT_NEAR(g.length(), 50.0, 1e-12);
  const CentreLinePoint p = g.At(25.0);
  EXPECT_NEAR(p.position.x(), 15.0, 1e-12);
  EXPECT_NEAR(p.position.y(), 20.0, 1e-12);
  EXPECT_NEAR(p.heading, std::atan2(40.0, 30.0), 1e-12);
  EXPECT_EQ(p.curvature, 0.0);
  EXPECT_NEAR(g.At(-5.0).position.norm(), 0.0, 1e-12);  // clamped on an open road
}

TEST(RoadGeometryTest, RoundedCornerIsAnArc) {
  // A right angle turning right (north, then east) rounded with radius 20 m.
  const RoadGeometry g(Road({{0, 0}, {100, 0}, {100, 100}}, 20));
  const double tangent = 20.0;  // R tan(45 deg)
  EXPECT_NEAR(g.length(), 200.0 - 2.0 * tangent + 20.0 * common::kPi / 2.0, 1e-9);
  const double mid = 100.0 - tangent + 20.0 * common::kPi / 4.0;
  const CentreLinePoint p = g.At(mid);
  EXPECT_NEAR(p.curvature, 1.0 / 20.0, 1e-12);  // right turn: positive
  EXPECT_NEAR(p.heading, common::kPi / 4.0, 1e-9);
  // Centre of the arc at (80, 20): the midpoint is 20 m from it.
  EXPECT_NEAR((p.position - Eigen::Vector2d(80, 20)).norm(), 20.0, 1e-9);
  // Continuous position and heading along the whole road.
  for (double s = 0.01; s < g.length(); s += 0.37) {
    const CentreLinePoint a = g.At(s - 0.005), b = g.At(s + 0.005);
    ASSERT_NEAR((b.position - a.position).norm(), 0.01, 1e-6) << "at " << s;
    ASSERT_LT(std::abs(b.heading - a.heading), 0.01 / 20.0 + 1e-9) << "at " << s;
  }
  EXPECT_NEAR(g.At(g.length()).position.x(), 100.0, 1e-9);
  EXPECT_NEAR(g.At(g.length()).position.y(), 100.0, 1e-9);
}

TEST(RoadGeometryTest, PerVertexRadius) {
  RoadOptions r = Road({{0, 0}, {100, 0}, {100, 100}, {200, 100}}, 20);
  r.point_radii = {std::nan(""), 30.0, std::nan(""), std::nan("")};
  const RoadGeometry g(r);
  // First corner (right turn) with 30 m, second (left turn) with the road's 20 m.
  EXPECT_NEAR(g.At(100.0 - 30.0 + 30.0 * common::kPi / 4.0).curvature, 1.0 / 30.0, 1e-12);
  const double second = (100.0 - 30.0) + 30.0 * common::kPi / 2.0 + (100.0 - 30.0 - 20.0) +
                        20.0 * common::kPi / 4.0;
  EXPECT_NEAR(g.At(second).curvature, -1.0 / 20.0, 1e-12);
}

TEST(RoadGeometryTest, ClosedRoadWraps) {
  const RoadGeometry g(Road({{0, 0}, {100, 0}, {100, 100}, {0, 100}}, 15, true));
  EXPECT_NEAR(g.length(), 400.0 - 8.0 * 15.0 + 2.0 * common::kPi * 15.0, 1e-9);
  EXPECT_NEAR((g.At(0.0).position - g.At(g.length()).position).norm(), 0.0, 1e-9);
  EXPECT_NEAR((g.At(10.0).position - g.At(10.0 + g.length()).position).norm(), 0.0, 1e-9);
  EXPECT_NEAR((g.At(-3.0).position - g.At(g.length() - 3.0).position).norm(), 0.0, 1e-9);
}

TEST(RoadGeometryTest, CornerTooTightForTheLanesIsNamed) {
  RoadOptions r = Road({{0, 0}, {3, 0}, {3, 3}}, 50);  // short segments shrink the radius to 3 m
  r.name = "alley";
  r.lanes = 2;
  try {
    RoadGeometry g(r);
    FAIL() << "accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("network.roads.alley.corner_radius_m"), std::string::npos)
        << e.what();
  }
}

TEST(RouteTest, UTurnsAndLapsOfParallelRoads) {
  const Scenario sc = testing::LoadScenario("default");
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& r : sc.roads) roads.emplace_back(r);
  const Route route = BuildRoute(sc, roads, 7);
  // 3 laps x 2 legs, joined by 5 U-turn connectors.
  int legs = 0, connectors = 0;
  for (const RoutePiece& p : route.pieces) (p.connector ? connectors : legs)++;
  EXPECT_EQ(legs, 6);
  EXPECT_EQ(connectors, 5);
  // Dense, continuous, and each U-turn turns by pi with a radius of about half the 7 m gap.
  double max_turn_rate = 0.0;
  for (size_t i = 1; i < route.samples.size(); ++i) {
    const PathSample& a = route.samples[i - 1];
    const PathSample& b = route.samples[i];
    const double ds = b.s - a.s;
    ASSERT_GT(ds, 0.0);
    ASSERT_LT(ds, 0.11);
    ASSERT_NEAR((b.position - a.position).norm(), ds, 1e-12);
    max_turn_rate = std::max(max_turn_rate, std::abs(b.heading - a.heading) / ds);
  }
  EXPECT_GT(1.0 / max_turn_rate, sc.vehicle.min_turn_radius_m);
  EXPECT_LT(1.0 / max_turn_rate, 3.6);
  EXPECT_NEAR(route.samples.back().heading - route.samples.front().heading, -5.0 * common::kPi,
              0.3);
}

TEST(RouteTest, PlansThatDoNotConnectAreNamed) {
  // A U-turn within one lane is tighter than the car can turn.
  try {
    testing::LoadScenario("default", {"plan.legs=[avenue forward lane=1, avenue reverse lane=1]"});
    FAIL() << "a reverse leg in a forward lane was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("plan.legs"), std::string::npos) << e.what();
  }
  Scenario sc = testing::LoadScenario("default", {"network.roads.avenue.lane_width_m=1.0"});
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& r : sc.roads) roads.emplace_back(r);
  try {
    BuildRoute(sc, roads, 1);
    FAIL() << "a U-turn of 0.5 m radius was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle.min_turn_radius_m"), std::string::npos)
        << e.what();
  }
  sc = testing::LoadScenario("default",
                             {"plan.legs=[avenue forward to=100, avenue forward from=200]"});
  roads.clear();
  for (const RoadOptions& r : sc.roads) roads.emplace_back(r);
  try {
    BuildRoute(sc, roads, 1);
    FAIL() << "a 100 m gap between legs was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("plan.max_connector_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wheelslam::simulation
