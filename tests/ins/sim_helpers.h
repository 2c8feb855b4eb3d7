// Test helpers: simulated wheel-IMU drives (the simulator's synthesis) and the ins options that
// describe them, as `wheelslam simulate --imu` and `wheelslam ins` build them.
#pragma once

#include <string>
#include <vector>

#include "apps/imu_synthesis_options.h"
#include "apps/ins_options.h"
#include "apps/simulation_options.h"
#include "common/config.h"
#include "ins/imu_data.h"
#include "ins/ins_options.h"
#include "simulation/imu_synthesis.h"
#include "simulation/scenario.h"
#include "simulation/simulator.h"

namespace wheelslam::ins::testing {

inline simulation::Scenario LoadScenario(const std::string& name,
                                         const std::vector<std::string>& overrides = {}) {
  common::Config config = common::Config::FromFile(std::string(WHEELSLAM_SOURCE_DIR) +
                                                   "/config/scenarios/" + name + ".yaml");
  for (const std::string& o : overrides) config.Override(o);
  simulation::Scenario s = apps::ReadScenario(&config, name);
  apps::ReadImuSynthesisOptions(&config);
  config.CheckAllKeysUsed();
  return s;
}

inline simulation::ImuSynthesisOptions CleanImu() {
  simulation::ImuSynthesisOptions o;
  o.gyro_arw_deg_per_sqrt_h = o.accel_vrw_mps_per_sqrt_h = 0.0;
  o.gyro_bias_deg_per_h = o.accel_bias_mgal = 0.0;
  o.gyro_scale_ppm = o.accel_scale_ppm = 0.0;
  return o;
}

inline InsOptions OptionsFor(const simulation::Scenario& sc, const simulation::ImuSynthesisOptions& o,
                             double initial_heading_rad) {
  common::Config config = common::Config::FromString(
      apps::InsConfigForSimulation(sc, o, initial_heading_rad), "ins.yaml");
  InsOptions options = apps::ReadInsOptions(&config);
  config.CheckAllKeysUsed();
  return options;
}

inline ImuData AsData(const simulation::ImuSynthesisResult& r) {
  ImuData d;
  d.source = "simulated";
  d.samples = r.samples;
  for (size_t i = 0; i < r.samples.size(); ++i) d.rows.push_back(static_cast<long>(i));
  return d;
}

}  // namespace wheelslam::ins::testing
