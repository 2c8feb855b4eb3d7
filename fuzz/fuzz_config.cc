// libFuzzer target: the config layer as `wheelslam run` uses it. The input is a YAML config, then
// after a line "--set" one KEY=VALUE assignment per line. Every key is read by the run's getters
// (front-end and back-end options, validated), unknown keys are checked, and the effective config
// must load again. Only ConfigError may come out.
#include <cstdint>
#include <string>

#include "common/config.h"
#include "common/error.h"
#include "pipeline/pipeline_options.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace wheelslam;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t split = input.find("\n--set\n");
  const std::string yaml = input.substr(0, split);
  try {
    common::Config config = common::Config::FromString(yaml, "fuzz.yaml");
    if (split != std::string::npos) {
      size_t begin = split + 7;
      while (begin <= input.size()) {
        size_t end = input.find('\n', begin);
        if (end == std::string::npos) end = input.size();
        const std::string assignment = input.substr(begin, end - begin);
        if (!assignment.empty()) config.Override(assignment);
        begin = end + 1;
      }
    }
    pipeline::ReadPipelineOptions(config);
    config.CheckAllKeysUsed();
    // The effective config is loadable and reads back to the same effective config.
    const std::string effective = config.EffectiveYaml();
    common::Config again = common::Config::FromString(effective, "effective.yaml");
    pipeline::ReadPipelineOptions(again);
    again.CheckAllKeysUsed();
    if (again.EffectiveYaml() != effective) __builtin_trap();
  } catch (const common::ConfigError&) {
  }
  return 0;
}
