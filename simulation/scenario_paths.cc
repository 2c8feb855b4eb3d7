#include "simulation/scenario_paths.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace wheelslam::simulation {

namespace fs = std::filesystem;

std::string CurrentExecutablePath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

std::vector<std::string> ScenarioSearchDirs(const std::string& executable_path) {
  std::vector<std::string> dirs;
  auto add = [&dirs](const fs::path& p) {
    const std::string s = p.lexically_normal().string();
    if (std::find(dirs.begin(), dirs.end(), s) == dirs.end()) dirs.push_back(s);
  };
  if (!executable_path.empty()) {
    const fs::path exe_dir = fs::path(executable_path).parent_path();
    add(exe_dir / ".." / "config" / "scenarios");
    add(exe_dir / ".." / "share" / "wheelslam" / "config" / "scenarios");  // installed (cmake/install.cmake)
    add(exe_dir / "config" / "scenarios");
  }
#ifdef WHEELSLAM_SIMULATION_SOURCE_DIR
  add(fs::path(WHEELSLAM_SIMULATION_SOURCE_DIR) / "config" / "scenarios");
#endif
  std::error_code ec;
  add(fs::current_path(ec) / "config" / "scenarios");
  return dirs;
}

std::vector<std::string> ListScenarios(const std::string& executable_path) {
  for (const std::string& dir : ScenarioSearchDirs(executable_path)) {
    std::error_code ec;
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
    }
    if (!names.empty()) {
      std::sort(names.begin(), names.end());
      return names;
    }
  }
  return {};
}

std::string ResolveScenario(const std::string& name_or_path, const std::string& executable_path) {
  std::error_code ec;
  const fs::path given(name_or_path);
  const std::string ext = given.extension().string();
  const bool looks_like_path =
      name_or_path.find('/') != std::string::npos || ext == ".yaml" || ext == ".yml";
  if (fs::is_regular_file(given, ec) || looks_like_path) {
    if (!fs::is_regular_file(given, ec)) {
      throw common::ConfigError(name_or_path + ": cannot open scenario file");
    }
    return name_or_path;
  }
  const std::vector<std::string> dirs = ScenarioSearchDirs(executable_path);
  for (const std::string& dir : dirs) {
    const fs::path candidate = fs::path(dir) / (name_or_path + ".yaml");
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
  }
  std::string searched, known;
  for (const std::string& dir : dirs) searched += (searched.empty() ? "" : ", ") + dir;
  for (const std::string& name : ListScenarios(executable_path)) {
    known += (known.empty() ? "" : ", ") + name;
  }
  throw common::ConfigError(
      "--scenario " + name_or_path + ": no scenario file " + name_or_path + ".yaml in " + searched +
      (known.empty() ? std::string() : "; known scenarios: " + known) + " (or give a file path)");
}

}  // namespace wheelslam::simulation
