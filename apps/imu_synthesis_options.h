// The `imu:` section of a scenario file (raw wheel-IMU synthesis, simulation/imu_synthesis.h) to
// simulation::ImuSynthesisOptions, and the ins config that matches the simulated sensor.
#pragma once

#include <string>

#include "common/config.h"
#include "common/option_table.h"
#include "simulation/imu_synthesis.h"
#include "simulation/scenario.h"

namespace wheelslam::apps {

/// The table of the `imu.` keys (common/option_table.h): the reader, the range checks and
/// simulation/README.md's imu key table come from it.
const common::OptionTable<simulation::ImuSynthesisOptions>& ImuSynthesisKeys();

/// Reads every `imu.` key (recorded for CheckAllKeysUsed and the effective scenario) and
/// validates. Throws ConfigError naming the file and key.
simulation::ImuSynthesisOptions ReadImuSynthesisOptions(common::Config* config);

/// A `wheelslam ins` config (ins: section) describing the simulated sensor: its mounting, rate,
/// error model and the true initial heading `initial_heading_rad`.
std::string InsConfigForSimulation(const simulation::Scenario& scenario,
                                   const simulation::ImuSynthesisOptions& options,
                                   double initial_heading_rad);

}  // namespace wheelslam::apps
