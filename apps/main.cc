// wheelslam: git-style subcommands (run, simulate, posegraph). Owns the mapping of errors to exit
// codes: 2 usage or config, 3 input data, 1 anything else (interfaces.md).
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "apps/command.h"
#include "common/error.h"

namespace wheelslam::apps {

std::vector<Command>& CommandRegistry() {
  static std::vector<Command> commands;
  return commands;
}

const char* Version() { return WHEELSLAM_VERSION; }

}  // namespace wheelslam::apps

namespace {

// A page fault costs about 10 us in a virtual machine, and a run of a few hundred particles
// touches a few thousand 4 KiB pages of heap. Let the heap grow in 64 MiB steps (reserving
// address space, not memory), keep large blocks in it rather than in mappings of their own, and
// advise its first 64 MiB for transparent huge pages: a fault then brings in 2 MiB.
void PrepareHeap() {
  constexpr size_t kStep = size_t{64} << 20;
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  mallopt(M_TOP_PAD, static_cast<int>(kStep));
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kStep / 2));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(2 * kStep));
  void* first = std::malloc(kStep / 4);  // more than the heap has free: it grows by the pad
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(first) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = reinterpret_cast<uintptr_t>(sbrk(0)) & ~(kHuge - 1);
#ifdef MADV_HUGEPAGE
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
  std::free(first);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace wheelslam;
  PrepareHeap();
  using common::ExitCode;
  CLI::App app{"wheelslam: SLAM with one wheel-mounted IMU (Wheel-SLAM front-end, Ceres back-end)",
               "wheelslam"};
  app.set_version_flag("--version", std::string("wheelslam ") + apps::Version());
  app.require_subcommand(1);
  std::vector<apps::Command> commands = apps::CommandRegistry();
  std::sort(commands.begin(), commands.end(),
            [](const apps::Command& a, const apps::Command& b) { return a.order < b.order; });
  std::function<int()> action;
  std::vector<std::function<int()>> actions(commands.size());
  for (size_t i = 0; i < commands.size(); ++i) {
    CLI::App* sub = app.add_subcommand(commands[i].name, commands[i].description);
    actions[i] = commands[i].setup(sub);
    sub->callback([&action, &actions, i] { action = actions[i]; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "wheelslam: " << e.what() << " (see wheelslam --help)\n";
    return static_cast<int>(ExitCode::kUsageOrConfig);
  }
  try {
    return action ? action() : static_cast<int>(ExitCode::kUsageOrConfig);
  } catch (const common::ConfigError& e) {
    std::cerr << "wheelslam: config error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kUsageOrConfig);
  } catch (const common::DataError& e) {
    std::cerr << "wheelslam: data error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kData);
  } catch (const std::exception& e) {
    std::cerr << "wheelslam: error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kFailure);
  }
}
