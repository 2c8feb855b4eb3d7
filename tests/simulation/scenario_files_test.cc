// Every shipped scenario file loads with no unknown key and validates; the effective scenario
// written next to the output reproduces the run.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "apps/simulation_options.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "simulation/scenario_paths.h"
#include "simulation/simulator.h"
#include "test_scenarios.h"
#include "tests/common/option_table_probe.h"

namespace wheelslam::simulation {
namespace {

TEST(ScenarioFilesTest, EveryScenarioLoadsAndValidates) {
  const std::string dir = std::string(WHEELSLAM_SOURCE_DIR) + "/config/scenarios";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    common::Config config = common::Config::FromFile(entry.path().string());
    if (!std::filesystem::exists(WHEELSLAM_SHARED_DATA) &&
        config.EffectiveYaml().find("kml") != std::string::npos) {
      std::cout << "skipped " << entry.path().filename() << ": it reads ../shared/data/routes/\n";
      continue;
    }
    Scenario s;
    ASSERT_NO_THROW(s = apps::ReadScenario(&config, entry.path().stem().string()));
    EXPECT_NO_THROW(config.CheckAllKeysUsed());
    EXPECT_NO_THROW(s.Validate());
    EXPECT_EQ(s.name, entry.path().stem().string());
    ++count;
  }
  EXPECT_GE(count, 5);
  for (const char* name : {"default", "parallel_roads", "circuit", "campus", "robot"}) {
    EXPECT_TRUE(std::filesystem::exists(testing::ScenarioPath(name))) << name;
  }
}

TEST(ScenarioFilesTest, RecordedRoutesAreDrivenAsRecorded) {
  if (!std::filesystem::exists(std::string(WHEELSLAM_SHARED_DATA) + "/routes")) {
    GTEST_SKIP() << "shared data absent: " << WHEELSLAM_SHARED_DATA << "/routes";
  }
  // The KML tracks: robot 1.28 km, car 12.2 km (../shared/data/README.md); the simulated drive
  // follows them within the rounding of their corners.
  struct Expect {
    const char* name;
    double km;
  };
  for (const Expect& e : {Expect{"robot_route", 1.276}, Expect{"car_route", 12.21}}) {
    const SimulationResult r = Simulate(testing::LoadScenario(e.name));
    EXPECT_NEAR(r.true_length_m / 1000.0, e.km, 0.01 * e.km) << e.name;
  }
}

TEST(ScenarioFilesTest, AMissingRouteFileIsOneConfigErrorNamingIt) {
  // Missing, or not a regular file (an endless device must not be read).
  for (const char* path : {"/nonexistent/route.kml", "/dev/zero"}) {
    try {
      testing::LoadScenario("robot_route", {std::string("network.roads.route.kml=") + path});
      FAIL() << "no error for " << path;
    } catch (const common::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("network.roads.route.kml"), std::string::npos) << what;
      EXPECT_NE(what.find(path), std::string::npos) << what;
    }
  }
}

TEST(ScenarioFilesTest, ScenarioLengthsAreThoseOfThePapersSequences) {
  // Lengths and speeds the issue asks for (interfaces of the paper's Table I).
  struct Expect {
    const char* name;
    double min_km, max_km, min_speed, max_speed;
  };
  for (const Expect& e :
       {Expect{"parallel_roads", 5.4, 6.0, 5.6, 6.2}, Expect{"circuit", 2.8, 3.8, 4.8, 6.0},
        Expect{"campus", 7.0, 9.0, 4.5, 6.0}, Expect{"robot", 1.2, 1.4, 1.2, 1.45},
        Expect{"default", 1.5, 3.0, 5.6, 6.3}}) {
    const SimulationResult r = Simulate(testing::LoadScenario(e.name));
    const double km = r.true_length_m / 1000.0, speed = r.true_length_m / r.duration_s;
    EXPECT_GE(km, e.min_km) << e.name;
    EXPECT_LE(km, e.max_km) << e.name;
    EXPECT_GE(speed, e.min_speed) << e.name;
    EXPECT_LE(speed, e.max_speed) << e.name;
  }
}

TEST(ScenarioFilesTest, EffectiveScenarioReproducesTheRun) {
  common::Config config = common::Config::FromFile(testing::ScenarioPath("default"));
  config.Override("plan.laps=2");
  config.Override("simulation.seed=17");
  config.Override("network.roads.avenue.points=[[0, 0], [200, 10], [320, 90]]");
  const Scenario first = apps::ReadScenario(&config, "default");
  config.CheckAllKeysUsed();
  common::Config again = common::Config::FromString(config.EffectiveYaml(), "effective.yaml");
  const Scenario second = apps::ReadScenario(&again, "default");
  again.CheckAllKeysUsed();
  EXPECT_EQ(second.seed, 17u);
  EXPECT_EQ(second.plan.laps, 2);
  EXPECT_EQ(common::EncodeDrBinary(Simulate(first).dr),
            common::EncodeDrBinary(Simulate(second).dr));
}

TEST(ScenarioFilesTest, BadValuesAreNamed) {
  auto message = [](const std::vector<std::string>& overrides) -> std::string {
    try {
      testing::LoadScenario("default", overrides);
    } catch (const common::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({"vehicle.speed_mps=0"}).find("vehicle.speed_mps"), std::string::npos);
  EXPECT_NE(message({"vehicle.speed_mps=fast"}).find("vehicle.speed_mps"), std::string::npos);
  EXPECT_NE(message({"plan.legs=[avenue sideways]"}).find("plan.legs[0]"), std::string::npos);
  EXPECT_NE(message({"plan.legs=avenue"}).find("plan.legs"), std::string::npos);
  EXPECT_NE(message({"network.roads.avenue.points=[[0, 0]]"}).find("network.roads.avenue.points"),
            std::string::npos);
  EXPECT_NE(message({"network.roads.avenue.points=[[0, 0], [1, x]]"}).find("point 1"),
            std::string::npos);
  EXPECT_NE(message({"errors.roll_lowpass_cutoff_m=0.5"}).find("errors.roll_lowpass_cutoff_m"),
            std::string::npos);
  EXPECT_NE(message({"terrain.modes=3"}).find("terrain.modes"), std::string::npos);
  EXPECT_NE(
      message({"network.roads.avenue.lane_widht_m=3"}).find("network.roads.avenue.lane_widht_m"),
      std::string::npos);
  EXPECT_NE(message({"plan.legs=[avenue reverse lane=1]"}).find("lane 1"), std::string::npos);
  const std::string file = message({"vehicle.max_accel_mps2=-2"});
  EXPECT_NE(file.find("default.yaml"), std::string::npos) << file;
}

TEST(ScenarioFilesTest, NamesResolveInTheSourceTree) {
  EXPECT_EQ(std::filesystem::path(ResolveScenario("circuit", "")).filename(), "circuit.yaml");
  const std::string exe = std::string(WHEELSLAM_SOURCE_DIR) + "/build-nowhere/wheelslam";
  EXPECT_TRUE(std::filesystem::exists(ResolveScenario("robot", exe)));
  EXPECT_THROW(ResolveScenario("no_such_scenario", exe), common::ConfigError);
  EXPECT_THROW(ResolveScenario("/nonexistent/file.yaml", exe), common::ConfigError);
  const std::vector<std::string> names = ListScenarios(exe);
  EXPECT_NE(std::find(names.begin(), names.end(), "campus"), names.end());
}

}  // namespace
}  // namespace wheelslam::simulation

namespace wheelslam::simulation {
namespace {

TEST(ScenarioKeysTest, ValidateAgreesWithTheTable) {
  common::Config config = common::Config::FromFile(testing::ScenarioPath("default"));
  const Scenario valid = apps::ReadScenario(&config, "default");
  // simulation.seed is a uint64_t: Validate cannot see a negative one (the table rejects it).
  wheelslam::testing::ExpectValidateRejectsOutsideEveryRange<Scenario>(
      apps::ScenarioKeys(), valid, [](const Scenario& s) { s.Validate(); }, "",
      {"simulation.seed"});
}

TEST(ScenarioKeysTest, MessagesAreTheValidatorsWords) {
  const auto message = [](const std::string& assignment) {
    common::Config config = common::Config::FromFile(testing::ScenarioPath("default"));
    config.Override(assignment);
    const std::string what =
        wheelslam::testing::ConfigErrorOf([&] { apps::ReadScenario(&config, "default"); });
    return what.substr(what.find(": key ") + 2);
  };
  EXPECT_EQ(message("vehicle.speed_mps=-6"), "key vehicle.speed_mps: got -6, expected (0, 50]");
  EXPECT_EQ(message("plan.lane_wander_correlation_m=0"),
            "key plan.lane_wander_correlation_m: got 0, expected (0, 1000000]");
  EXPECT_EQ(message("terrain.seed=-1"),
            "key terrain.seed: got -1, expected >= 0 (0 = from the simulation seed)");
  EXPECT_EQ(message("simulation.seed=-1"), "key simulation.seed: got -1, expected >= 0");
}

}  // namespace
}  // namespace wheelslam::simulation
