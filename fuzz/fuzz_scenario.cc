// libFuzzer target: scenario files as `wheelslam simulate` reads them (the YAML layer, every
// scenario getter and the scenario's validation); simulation itself is left to the tests.
#include <cstdint>
#include <string>

#include "apps/simulation_options.h"
#include "common/config.h"
#include "common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace wheelslam;
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    common::Config config = common::Config::FromString(yaml, "fuzz_scenario.yaml");
    const simulation::Scenario scenario = apps::ReadScenario(&config, "fuzz");
    config.CheckAllKeysUsed();
    scenario.Validate();
  } catch (const common::ConfigError&) {
  }
  return 0;
}
