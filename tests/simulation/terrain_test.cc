// The terrain: the roll depends on position and direction like a real surface's lateral slope.
#include "simulation/terrain.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/angles.h"
#include "simulation/road_geometry.h"
#include "test_scenarios.h"

namespace wheelslam::simulation {
namespace {

class TerrainTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scenario_ = testing::LoadScenario("parallel_roads");
    for (const RoadOptions& r : scenario_.roads) roads_.emplace_back(r);
  }
  Scenario scenario_;
  std::vector<RoadGeometry> roads_;
};

TEST_F(TerrainTest, SamePlaceOtherDirectionReadsTheOppositeSlope) {
  const Terrain terrain(scenario_, roads_, 11);
  const RoadGeometry& g = roads_[0];
  for (double u = 5.0; u < g.length() - 5.0; u += 7.3) {
    for (double y : {-3.5, -1.0, 0.7, 3.5}) {
      const CentreLinePoint c = g.At(u);
      const Eigen::Vector2d p = c.position + y * Right(c.heading);
      const double forward = terrain.World(p, c.heading) + terrain.RoadTerms({0, u, y, 1});
      const double reverse =
          terrain.World(p, c.heading + common::kPi) + terrain.RoadTerms({0, u, y, -1});
      ASSERT_NEAR(forward, -reverse, 1e-12) << "station " << u << " lateral " << y;
    }
  }
}

TEST_F(TerrainTest, TheTwoCarriagewaysReadDifferentProfilesWithTheSameCrown) {
  const Terrain terrain(scenario_, roads_, 11);
  const RoadGeometry& g = roads_[0];
  // Forward in the right carriageway (+3.5 m) and reverse in the left one (-3.5 m): both read the
  // -1.6 deg cross-fall, but their fluctuations are not the same profile mirrored.
  std::vector<double> f, r;
  double mean_f = 0.0, mean_r = 0.0;
  for (double u = 0.0; u < g.length(); u += 0.5) {
    const CentreLinePoint c = g.At(u);
    f.push_back(terrain.World(c.position + 3.5 * Right(c.heading), c.heading) +
                terrain.RoadTerms({0, u, 3.5, 1}));
    r.push_back(terrain.World(c.position - 3.5 * Right(c.heading), c.heading + common::kPi) +
                terrain.RoadTerms({0, u, -3.5, -1}));
    mean_f += f.back();
    mean_r += r.back();
  }
  mean_f /= f.size();
  mean_r /= r.size();
  EXPECT_NEAR(common::RadToDeg(mean_f), -1.6, 0.4);
  EXPECT_NEAR(common::RadToDeg(mean_r), -1.6, 0.4);
  // The shared cross-fall profile makes them positively correlated (the real file: +0.34), the
  // bends' banking and the lane irregularities, which flip, keep them far from identical.
  double sff = 0.0, srr = 0.0, sfr = 0.0;
  for (size_t i = 0; i < f.size(); ++i) {
    sff += (f[i] - mean_f) * (f[i] - mean_f);
    srr += (r[i] - mean_r) * (r[i] - mean_r);
    sfr += (f[i] - mean_f) * (r[i] - mean_r);
  }
  const double corr = sfr / std::sqrt(sff * srr);
  EXPECT_GT(corr, 0.0);
  EXPECT_LT(corr, 0.85);
}

TEST_F(TerrainTest, SuperelevationBanksTowardsTheInside) {
  Scenario flat = scenario_;
  flat.terrain.crossfall_std_deg = flat.terrain.lane_std_deg = flat.terrain.bank_std_deg = 0.0;
  const Terrain terrain(flat, roads_, 3);
  // The avenue's first bend turns left (heading falls from 51 to 18 deg): banked to the left,
  // the roll there reads above the cross-fall going forward, below it in reverse.
  const RoadGeometry& g = roads_[0];
  double u_left = 0.0, k_min = 0.0;
  for (double u = 0.0; u < g.length(); u += 1.0) {
    if (g.At(u).curvature < k_min) {
      k_min = g.At(u).curvature;
      u_left = u;
    }
  }
  ASSERT_LT(k_min, 0.0);
  const double crown = common::DegToRad(-1.6);
  EXPECT_GT(terrain.RoadTerms({0, u_left, 3.5, 1}), crown + common::DegToRad(0.3));
  EXPECT_LT(terrain.RoadTerms({0, u_left, -3.5, -1}), crown - common::DegToRad(0.3));
  // On the straight part far from any bend only the cross-fall remains.
  Scenario no_curves = flat;
  no_curves.terrain.superelevation_deg = 0.0;
  const Terrain plain(no_curves, roads_, 3);
  EXPECT_NEAR(plain.RoadTerms({0, u_left, 3.5, 1}), crown, 1e-6);
  EXPECT_NEAR(plain.RoadTerms({0, u_left, -3.5, -1}), crown, 1e-6);
}

TEST_F(TerrainTest, SeedFixesTheSurface) {
  const Terrain a(scenario_, roads_, 5), b(scenario_, roads_, 5), c(scenario_, roads_, 6);
  const RoadPlace place{0, 123.4, 3.2, 1};
  EXPECT_EQ(a.RoadTerms(place), b.RoadTerms(place));
  EXPECT_NE(a.RoadTerms(place), c.RoadTerms(place));
  EXPECT_EQ(a.World({10, 20}, 0.3), b.World({10, 20}, 0.3));
}

}  // namespace
}  // namespace wheelslam::simulation
