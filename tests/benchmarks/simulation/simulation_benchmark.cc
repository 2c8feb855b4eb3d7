// Time to simulate each shipped scenario (route, timing, terrain, error model, low-pass), and
// the rows per second. Run: build/tests/benchmarks/simulation/simulation_benchmark
#include <benchmark/benchmark.h>

#include <string>

#include "apps/simulation_options.h"
#include "common/config.h"
#include "simulation/simulator.h"

namespace {

wheelslam::simulation::Scenario Load(const std::string& name) {
  wheelslam::common::Config config = wheelslam::common::Config::FromFile(
      std::string(WHEELSLAM_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
  wheelslam::simulation::Scenario s = wheelslam::apps::ReadScenario(&config, name);
  config.CheckAllKeysUsed();
  return s;
}

void BM_Simulate(benchmark::State& state, const std::string& name) {
  const wheelslam::simulation::Scenario scenario = Load(name);
  size_t rows = 0;
  for (auto _ : state) {
    const wheelslam::simulation::SimulationResult r = wheelslam::simulation::Simulate(scenario);
    rows = r.dr.size();
    benchmark::DoNotOptimize(r.dr.data());
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows) * state.iterations(),
                                                    benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_Simulate, default, std::string("default"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Simulate, parallel_roads, std::string("parallel_roads"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Simulate, circuit, std::string("circuit"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Simulate, campus, std::string("campus"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Simulate, robot, std::string("robot"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
