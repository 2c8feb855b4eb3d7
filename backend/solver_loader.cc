// Loading the solver module (solver_module.h): no Ceres symbols here.
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <filesystem>
#include <stdexcept>

#include "backend/solver_module.h"

namespace wheelslam::backend {
namespace {

std::string BesideExecutable(const char* name) {
  char buffer[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) return name;  // dlopen's own search then
  buffer[n] = '\0';
  return (std::filesystem::path(buffer).parent_path() / name).string();
}

const SolverModule& Load(const std::string& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    throw std::runtime_error("cannot load the solver module " + path + ": " + dlerror() +
                             " (it is built beside the wheelslam executable; runs with "
                             "backend.enabled=false do not need it)");
  }
  using Entry = const SolverModule* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "wheelslam_solver_module"));
  const SolverModule* module = entry != nullptr ? entry() : nullptr;
  const SolverModule expected;
  if (module == nullptr || module->abi_version != expected.abi_version ||
      module->backend_options_size != expected.backend_options_size ||
      module->g2o_graph_size != expected.g2o_graph_size || module->make_smoother == nullptr ||
      module->solve_g2o == nullptr) {
    dlclose(handle);
    throw std::runtime_error(path + ": not a solver module of this build (rebuild wheelslam)");
  }
  return *module;  // the module stays loaded for the life of the process
}

}  // namespace

const SolverModule& LoadSolverModule(const std::string& module_path) {
  // Loaded once, thread-safely; a failed load throws and is tried again on the next call.
  static const SolverModule& module =
      Load(module_path.empty() ? BesideExecutable(kSolverModuleName) : module_path);
  return module;
}

}  // namespace wheelslam::backend
