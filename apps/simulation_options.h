// Scenario files (config/scenarios/*.yaml) to simulation::Scenario: every YAML key of the
// simulator is read here and only here (keys and defaults: simulation/README.md).
#pragma once

#include <string>

#include "common/config.h"
#include "common/option_table.h"
#include "simulation/scenario.h"

namespace wheelslam::apps {

/// The table of the scenario keys (common/option_table.h): the reader, the range checks and
/// simulation/README.md's key table come from it.
const common::OptionTable<simulation::Scenario>& ScenarioKeys();

/// Reads every scenario key from `config` (recording each one, so that CheckAllKeysUsed() and
/// EffectiveYaml() work afterwards) and validates the result. Throws ConfigError naming the file
/// and the key. `default_name` names a scenario without simulation.name.
simulation::Scenario ReadScenario(common::Config* config, const std::string& default_name);

}  // namespace wheelslam::apps
