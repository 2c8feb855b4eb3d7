// Subcommands of the `wheelslam` executable register themselves here (one file per command), so
// main.cc owns only argument dispatch and the mapping of errors to exit codes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace wheelslam::apps {

/// A subcommand: `setup` adds its options to `sub` and returns the action that runs it; the
/// action returns the exit code and throws common::ConfigError / common::DataError on bad input.
struct Command {
  std::string name;
  std::string description;
  std::function<std::function<int()>(CLI::App* sub)> setup;
  int order = 100;  ///< position in --help
};

std::vector<Command>& CommandRegistry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { CommandRegistry().push_back(std::move(command)); }
};

/// Version string of the project (from CMake).
const char* Version();

}  // namespace wheelslam::apps
