// Front-end speed on the real Seq. 1 file (shared/data, skipped when absent) and on synthetic laps:
// 100, 1,000 and 10,000 particles. Memory is reported as the map store's footprint; the whole
// process (wall time and peak RSS) is measured by scripts/benchmark_frontend.sh.
#include <benchmark/benchmark.h>

#include <cmath>
#include <fstream>
#include <string>

#include "common/angles.h"
#include "common/dr_io.h"
#include "frontend/particle_filter.h"

namespace {

using wheelslam::common::DrSequence;

const DrSequence* Seq1() {
  static const DrSequence* seq = [] {
    const std::string path = std::string(WHEELSLAM_SHARED_DATA) + "/wheelslam-seq1/wheel-ins_DR.bin";
    if (!std::ifstream(path).good()) return static_cast<DrSequence*>(nullptr);
    return new DrSequence(wheelslam::common::ReadDrFile(path));
  }();
  return seq;
}

// Args: particles, data fraction in percent, threads (0 = all cores).
void BM_FrontendSeq1(benchmark::State& state) {
  const DrSequence* seq = Seq1();
  if (seq == nullptr) {
    state.SkipWithError("shared data absent: ../shared/data/wheelslam-seq1/wheel-ins_DR.bin");
    return;
  }
  const int rows = static_cast<int>(std::floor(seq->rows.size() * state.range(1) / 100.0));
  wheelslam::frontend::FrontendOptions options;
  options.particles = static_cast<int>(state.range(0));
  options.threads = static_cast<int>(state.range(2));
  options.initial_heading = wheelslam::common::DegToRad(27.58);
  long long accepted = 0, resamplings = 0;
  double map_mib = 0.0;
  for (auto _ : state) {
    wheelslam::frontend::ParticleFilter filter(options);
    for (int i = 0; i < rows; ++i) filter.Step(seq->rows[i]);
    benchmark::DoNotOptimize(filter.WeightedMean());
    accepted = filter.stats().accepted;
    resamplings = filter.stats().resamplings;
    map_mib = static_cast<double>(filter.MapBytes()) / (1024.0 * 1024.0);
  }
  state.counters["map_MiB"] = map_mib;
  state.counters["rows"] = rows;
  state.counters["accepted"] = static_cast<double>(accepted);
  state.counters["resamplings"] = static_cast<double>(resamplings);
  state.counters["ns_per_particle_row"] = benchmark::Counter(
      static_cast<double>(rows) * options.particles,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_FrontendSeq1)
    ->Args({100, 50, 1})
    ->Args({100, 50, 0})
    ->Args({1000, 50, 0})
    ->Args({10000, 100, 0})
    ->Args({10000, 100, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
