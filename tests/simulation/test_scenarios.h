// Test helper: scenario files of config/scenarios loaded as `wheelslam simulate` loads them.
#pragma once

#include <string>
#include <vector>

#include "apps/simulation_options.h"
#include "common/config.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation::testing {

inline std::string ScenarioPath(const std::string& name) {
  return std::string(WHEELSLAM_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml";
}

inline Scenario LoadScenario(const std::string& name,
                             const std::vector<std::string>& overrides = {}) {
  common::Config config = common::Config::FromFile(ScenarioPath(name));
  for (const std::string& o : overrides) config.Override(o);
  Scenario s = apps::ReadScenario(&config, name);
  config.CheckAllKeysUsed();
  return s;
}

}  // namespace wheelslam::simulation::testing
