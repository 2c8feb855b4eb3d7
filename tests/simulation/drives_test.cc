// Multi-drive worlds (simulation/drives.h): the drives' seeds, their default plans (rotated start,
// even drives reversed), a drive's own plan from the scenario's drives section, and one world in
// one frame: the bank under the wheel at one place is the same in every drive, and drive k's truth
// starts at its start point in drive 1's frame.
#include "simulation/drives.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "common/angles.h"
#include "common/dr_io.h"
#include "simulation/road_geometry.h"
#include "simulation/simulator.h"
#include "simulation/terrain.h"
#include "test_scenarios.h"
#include "tests/common/option_table_probe.h"

namespace wheelslam::simulation {
namespace {

using testing::LoadScenario;

std::vector<std::string> Phrases(const std::vector<LegOptions>& legs) {
  std::vector<std::string> out;
  for (const LegOptions& leg : legs) out.push_back(LegPhrase(leg));
  return out;
}

TEST(DrivesTest, DriveOneKeepsTheScenarioSeedTheOthersHaveTheirOwn) {
  EXPECT_EQ(DriveSeed(7, 1), 7u);
  std::set<uint64_t> seeds;
  for (int k = 2; k <= kMaxDrives; ++k) {
    const uint64_t seed = DriveSeed(7, k);
    EXPECT_GE(seed, 1u);
    EXPECT_LE(seed, 2147483647u);  // a --seed value
    EXPECT_EQ(seed, DriveSeed(7, k));
    EXPECT_NE(seed, DriveSeed(8, k));
    seeds.insert(seed);
  }
  EXPECT_EQ(seeds.size(), static_cast<size_t>(kMaxDrives - 1));
}

TEST(DrivesTest, EvenDrivesDriveTheTwoWayPlanInReverseAndEachStartsFurtherOn) {
  const Scenario campus = LoadScenario("campus");
  const DrivePlan first = PlanOfDrive(campus, 1, 2);
  EXPECT_FALSE(first.reverse);
  EXPECT_EQ(Phrases(first.legs), Phrases(campus.plan.legs));
  // Drive 2 of 2: the legs reversed (south_loop reverse, spine forward, west reverse, east
  // reverse, spine reverse), starting round(5 / 2) = 3 legs on.
  const DrivePlan second = PlanOfDrive(campus, 2, 2);
  EXPECT_TRUE(second.reverse);
  EXPECT_EQ(second.start_leg, 3);
  EXPECT_EQ(Phrases(second.legs),
            (std::vector<std::string>{"east reverse", "spine reverse", "south_loop reverse",
                                      "spine forward", "west reverse"}));
  EXPECT_EQ(second.laps, campus.plan.laps);
  // Drive 3 of 3: forward, round(2 * 5 / 3) = 3 legs on.
  const DrivePlan third = PlanOfDrive(campus, 3, 3);
  EXPECT_FALSE(third.reverse);
  EXPECT_EQ(Phrases(third.legs),
            (std::vector<std::string>{"spine reverse", "south_loop forward", "spine forward",
                                      "east forward", "west forward"}));
}

TEST(DrivesTest, ReversingSwapsTheStationsMirrorsTheLaneAndTwiceIsTheSamePlan) {
  const Scenario robot = LoadScenario(
      "robot", {"plan.legs=[stem forward lane=1, bar reverse lane=0 from=37.5, bar forward]",
                "plan.laps=1"});
  const std::vector<LegOptions> reversed = ReverseLegs(robot, robot.plan.legs);
  EXPECT_EQ(Phrases(reversed), (std::vector<std::string>{"bar reverse", "bar forward lane=1 to=37.5",
                                                         "stem reverse lane=0"}));
  EXPECT_EQ(Phrases(ReverseLegs(robot, reversed)), Phrases(robot.plan.legs));
  // The reversed plan drives (the scenario checks its lanes and stations).
  Scenario driven = robot;
  driven.plan.legs = reversed;
  EXPECT_NO_THROW(Simulate(driven));
}

TEST(DrivesTest, AReversedLapThatDoesNotDriveKeepsTheLegsDirection) {
  // Campus seed 6, drive 2 of 2: the reversed lap's right turn from south_loop onto the spine is
  // tighter than vehicle.min_turn_radius_m with this drive's draws (its wander changes side).
  const Scenario sc = LoadScenario("campus", {"simulation.seed=6"});
  const SimulationResult first = Simulate(sc);
  EXPECT_TRUE(PlanOfDrive(sc, 2, 2).reverse);
  Scenario reversed = DriveScenario(sc, 2, 2, first.start_position);
  reversed.plan.legs = PlanOfDrive(sc, 2, 2).legs;
  EXPECT_NE(wheelslam::testing::ConfigErrorOf([&] { Simulate(reversed); }), "no error");
  DrivePlan plan;
  const Scenario drive = DriveScenario(sc, 2, 2, first.start_position, &plan);
  EXPECT_FALSE(plan.reverse);
  EXPECT_TRUE(plan.reverse_dropped);
  EXPECT_EQ(Phrases(drive.plan.legs), Phrases(PlanOfDrive(sc, 2, 2, false).legs));
  EXPECT_NO_THROW(Simulate(drive));
  // Seed 1's reversed lap drives: kept.
  const Scenario one = LoadScenario("campus");
  DrivePlan kept;
  DriveScenario(one, 2, 2, Simulate(one).start_position, &kept);
  EXPECT_TRUE(kept.reverse);
  EXPECT_FALSE(kept.reverse_dropped);
  // A drive's own reverse is not dropped: its lap does not drive, an error.
  const Scenario own = LoadScenario("campus", {"simulation.seed=6", "drives.2.reverse=true"});
  DrivePlan asked;
  const Scenario own_drive = DriveScenario(own, 2, 2, first.start_position, &asked);
  EXPECT_TRUE(asked.reverse);
  EXPECT_NE(wheelslam::testing::ConfigErrorOf([&] { Simulate(own_drive); }), "no error");
}

TEST(DrivesTest, AOneWayPlanIsNotReversedAndOneLegRoundAClosedRoadStartsFurtherRound) {
  const Scenario circuit = LoadScenario("circuit");
  EXPECT_FALSE(TwoWay(circuit, circuit.plan.legs));
  const DrivePlan second = PlanOfDrive(circuit, 2, 2);
  EXPECT_FALSE(second.reverse);
  ASSERT_EQ(second.legs.size(), 1u);
  const double length = RoadGeometry(circuit.roads.front()).length();
  EXPECT_DOUBLE_EQ(second.legs.front().from_m, length / 2.0);
  EXPECT_DOUBLE_EQ(second.legs.front().to_m, length / 2.0);
  // Still whole laps round the ring: the same length within the lane offsets' differences.
  const SimulationResult a = Simulate(circuit);
  const SimulationResult b = Simulate(DriveScenario(circuit, 2, 2, a.start_position));
  EXPECT_NEAR(b.true_length_m, a.true_length_m, 0.02 * a.true_length_m);
  EXPECT_GT(std::hypot(b.truth.front().north, b.truth.front().east), 100.0);
}

TEST(DrivesTest, TheDrivesSectionGivesADriveItsOwnPlan) {
  const Scenario sc = LoadScenario(
      "campus", {"drives.2.legs=[spine forward, east forward, south_loop forward]",
                 "drives.2.laps=1", "drives.2.start_leg=1", "drives.3.reverse=true",
                 "drives.3.start_leg=0"});
  const DrivePlan second = PlanOfDrive(sc, 2, 3);
  EXPECT_FALSE(second.reverse);  // given legs are driven as given unless reverse is set
  EXPECT_EQ(second.laps, 1);
  EXPECT_EQ(Phrases(second.legs), (std::vector<std::string>{"east forward", "south_loop forward",
                                                            "spine forward"}));
  const DrivePlan third = PlanOfDrive(sc, 3, 3);
  EXPECT_TRUE(third.reverse);
  EXPECT_EQ(Phrases(third.legs), Phrases(ReverseLegs(sc, sc.plan.legs)));
  // Drive 2's plan drives (its legs join).
  const SimulationResult first = Simulate(sc);
  const Scenario drive2 = DriveScenario(sc, 2, 3, first.start_position);
  EXPECT_EQ(drive2.plan.laps, 1);
  EXPECT_NO_THROW(Simulate(drive2));
}

TEST(DrivesTest, BadDrivesSectionsNameTheKey) {
  const auto message = [](const std::string& scenario, const std::vector<std::string>& keys) {
    const std::string what =
        wheelslam::testing::ConfigErrorOf([&] { LoadScenario(scenario, keys); });
    const size_t at = what.find("key ");
    return at == std::string::npos ? what : what.substr(at);
  };
  EXPECT_EQ(message("default", {"drives.1.laps=2"}),
            "key drives.1: got 1, expected a drive number 2..64 (drive 1 drives the scenario's own "
            "plan)");
  EXPECT_EQ(message("default", {"drives.65.laps=2"}).substr(0, 25), "key drives.65: got 65, ex");
  EXPECT_EQ(message("default", {"drives.two.laps=2"}),
            "key drives.two: expected a drive number 2..64");
  EXPECT_EQ(message("default", {"drives.2.laps=0"}), "key drives.2.laps: got 0, expected [1, 1000]");
  EXPECT_EQ(message("default", {"drives.2.start_leg=2"}),
            "key drives.2.start_leg: got 2, expected [0, 1]");
  EXPECT_NE(message("default", {"drives.2.legs=[avenue backwards]"}).find("key drives.2.legs[0]: "),
            std::string::npos);
  EXPECT_EQ(message("circuit", {"drives.2.reverse=true"}),
            "key drives.2.reverse: road 'ring' is one-way, it cannot be driven in reverse");
  EXPECT_NE(message("default", {"drives.2.lapz=2"}).find("drives.2.lapz"), std::string::npos);
  EXPECT_EQ(message("default", {"drives.2.legs=[]"}),
            "key drives.2.legs: empty, expected at least one leg");
  EXPECT_NE(message("default", {"drives=3"}).find("key drives: expected a section"),
            std::string::npos);
  EXPECT_NE(message("default", {"simulation.frame_origin_m=[1]"})
                .find("key simulation.frame_origin_m: expected [north, east]"),
            std::string::npos);
}

TEST(DrivesTest, TheTerrainSeedTakesAnySixtyFourBitValueSoADriveCanPinItsWorld) {
  EXPECT_EQ(LoadScenario("default", {"terrain.seed=18446744073709551615"}).terrain.seed,
            18446744073709551615u);
  const std::string what = wheelslam::testing::ConfigErrorOf(
      [] { LoadScenario("default", {"terrain.seed=18446744073709551616"}); });
  EXPECT_NE(what.find("key terrain.seed: got 18446744073709551616, expected >= 0"),
            std::string::npos)
      << what;
  // The derived seed of a default scenario is one such value; pinned, it is the same world.
  const Scenario sc = LoadScenario("default");
  Scenario pinned = sc;
  pinned.terrain.seed = TerrainSeed(sc);
  EXPECT_GT(pinned.terrain.seed, uint64_t{1} << 31);
  EXPECT_EQ(common::EncodeDrBinary(Simulate(pinned).dr), common::EncodeDrBinary(Simulate(sc).dr));
}

TEST(DrivesTest, DriveOneIsTheScenarioAndDriveKStartsAtItsStartInDriveOnesFrame) {
  const Scenario sc = LoadScenario("default", {"simulation.seed=3"});
  const SimulationResult plain = Simulate(sc);
  const SimulationResult first = Simulate(DriveScenario(sc, 1, 3, plain.start_position));
  EXPECT_EQ(common::EncodeDrBinary(first.dr), common::EncodeDrBinary(plain.dr));
  for (int k = 2; k <= 3; ++k) {
    const Scenario drive = DriveScenario(sc, k, 3, plain.start_position);
    EXPECT_EQ(drive.seed, DriveSeed(3, k));
    EXPECT_EQ(drive.terrain.seed, TerrainSeed(sc));
    const SimulationResult r = Simulate(drive);
    EXPECT_DOUBLE_EQ(r.truth.front().north, r.start_position.x() - plain.start_position.x());
    EXPECT_DOUBLE_EQ(r.truth.front().east, r.start_position.y() - plain.start_position.y());
    // Drive k starts at the far end of the avenue (its second leg), some 340 m away.
    EXPECT_GT(std::hypot(r.truth.front().north, r.truth.front().east), 300.0);
    // Its DR starts as any: row 0 with distance 0 and the absolute initial heading.
    EXPECT_EQ(r.dr.front().distance, 0.0);
    EXPECT_NEAR(common::WrapAngle(r.dr.front().heading_increment - r.truth.front().heading), 0.0,
                common::DegToRad(1.0));
  }
}

// For each row of `b`, the bank difference to the nearest row of `a` within 0.1 m heading the
// same way (within 10 deg); the differences' absolute values, in degrees.
std::vector<double> BankDifferencesAtTheSamePlace(const SimulationResult& a,
                                                  const SimulationResult& b) {
  std::vector<double> out;
  for (size_t i = 0; i < b.truth.size(); i += 5) {
    const TruthRow& q = b.truth[i];
    double best = 0.1;
    const TruthRow* match = nullptr;
    for (const TruthRow& p : a.truth) {
      const double d = std::hypot(p.north - q.north, p.east - q.east);
      if (d < best && std::abs(common::WrapAngle(p.heading - q.heading)) < common::DegToRad(10.0)) {
        best = d;
        match = &p;
      }
    }
    if (match != nullptr) out.push_back(common::RadToDeg(std::abs(match->bank - q.bank)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(DrivesTest, EveryDriveFeelsTheSameBankAtTheSamePlace) {
  const Scenario sc = LoadScenario("default", {"simulation.seed=3"});
  const SimulationResult first = Simulate(sc);
  const SimulationResult second = Simulate(DriveScenario(sc, 2, 2, first.start_position));
  const std::vector<double> same = BankDifferencesAtTheSamePlace(first, second);
  ASSERT_GT(same.size(), 100u);
  // Another world (the terrain not pinned) under the same drive: the banks differ.
  Scenario unpinned = DriveScenario(sc, 2, 2, first.start_position);
  unpinned.terrain.seed = 0;
  const std::vector<double> other = BankDifferencesAtTheSamePlace(first, Simulate(unpinned));
  ASSERT_GT(other.size(), 100u);
  const double same_median = same[same.size() / 2], other_median = other[other.size() / 2];
  // Within what the lane offsets (0.3 m std) and 0.1 m along the road allow.
  EXPECT_LT(same_median, 0.01) << "other world's median " << other_median;
  EXPECT_LT(same[same.size() * 95 / 100], 0.05);
  EXPECT_GT(other_median, 0.1);
}

}  // namespace
}  // namespace wheelslam::simulation
