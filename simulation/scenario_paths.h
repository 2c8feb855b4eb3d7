// Finding a scenario by name: config/scenarios/NAME.yaml in the source tree of the executable.
#pragma once

#include <string>
#include <vector>

namespace wheelslam::simulation {

/// The folders searched for NAME.yaml, in order: <exe dir>/../config/scenarios,
/// <exe dir>/config/scenarios, the source tree compiled in, ./config/scenarios.
std::vector<std::string> ScenarioSearchDirs(const std::string& executable_path);

/// `name_or_path` is a file path when it names an existing file or contains '/' or ends in
/// .yaml/.yml; otherwise the first NAME.yaml found in the search folders. Throws ConfigError
/// naming the folders searched and the scenarios found there when nothing matches.
std::string ResolveScenario(const std::string& name_or_path, const std::string& executable_path);

/// Names of the scenarios (file stems) in the first search folder that has any.
std::vector<std::string> ListScenarios(const std::string& executable_path);

/// Path of the running executable (/proc/self/exe), "" when unknown.
std::string CurrentExecutablePath();

}  // namespace wheelslam::simulation
