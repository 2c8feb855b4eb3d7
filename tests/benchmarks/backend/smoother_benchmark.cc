// The Smoother on Seq. 1 (5848 rows) fed the 239 closures the reference filter accepted with one
// zero-noise particle, re-solving after every row that changes the closure set, as `wheelslam
// run` does: total time, solves, iterations, time per solve, peak memory, and the lap
// consistency of DR and smoothed trajectories. A second load emulates a 100-particle run's best
// lineage switching: every 50 rows (seeded) the lineage drops a random part of its last 30
// closures and takes them back 25 rows later, so the closure set changes far more often.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>

#include "backend/smoother.h"
#include "common/angles.h"
#include "common/random.h"
#include "tests/backend/lap_consistency.h"
#include "tests/backend/seq1_data.h"

namespace wheelslam::backend {
namespace {

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

/// range(0): 0 = the reference lineage, 1 = with emulated lineage switches;
/// range(1): 0 = zero motion noise (as the reference run), 1 = the front-end's default noise.
void BM_SmootherSeq1(benchmark::State& state) {
  if (!testing::Seq1Available()) {
    state.SkipWithError(("shared data absent: " + testing::Seq1Dir()).c_str());
    return;
  }
  const common::DrSequence seq = common::ReadDrFile(testing::Seq1Dir() + "/wheel-ins_DR.bin");
  const std::vector<common::LoopClosure> closures =
      testing::ReadReferenceClosures(testing::Seq1Dir() + "/reference_events_default.csv");
  const int n = static_cast<int>(seq.rows.size() * 0.5);
  const bool switches = state.range(0) == 1;
  const bool noise = state.range(1) == 1;
  // The lineage at each row, built before timing.
  std::vector<std::vector<common::LoopClosure>> lineage_at(n);
  {
    common::Rng rng(42);
    std::vector<common::LoopClosure> lineage;
    std::vector<common::LoopClosure> dropped;
    int restore_at = -1;
    size_t next = 0;
    for (int row = 0; row < n; ++row) {
      while (next < closures.size() && closures[next].row <= row) {
        lineage.push_back(closures[next++]);
      }
      if (switches && row == restore_at) {
        lineage.insert(lineage.end(), dropped.begin(), dropped.end());
        std::sort(lineage.begin(), lineage.end(),
                  [](const auto& a, const auto& b) { return a.row < b.row; });
        dropped.clear();
      }
      if (switches && row % 50 == 0 && dropped.empty() && lineage.size() > 30) {
        std::vector<common::LoopClosure> kept(lineage.begin(), lineage.end() - 30);
        for (auto it = lineage.end() - 30; it != lineage.end(); ++it) {
          (rng.Uniform() < 0.5 ? dropped : kept).push_back(*it);
        }
        lineage = kept;
        restore_at = row + 25;
      }
      lineage_at[row] = lineage;
    }
  }
  int solves = 0;
  std::vector<common::Pose2> poses;
  std::vector<common::Pose2> dr;
  std::vector<SolveReport> reports;
  for (auto _ : state) {
    Smoother smoother(BackendOptions(), seq.rows, n, common::DegToRad(27.58), noise ? 0.05 : 0.0,
                      noise ? common::DegToRad(0.05) : 0.0);
    solves = 0;
    for (int row = 0; row < n; ++row) solves += smoother.Update(row, lineage_at[row]) ? 1 : 0;
    smoother.Finish(lineage_at[n - 1]);
    state.PauseTiming();
    poses = smoother.poses();
    dr = smoother.dead_reckoning();
    reports = smoother.solves();
    state.ResumeTiming();
  }
  int iterations = 0, max_iterations = 0, not_converged = 0;
  double solve_seconds = 0.0, max_solve = 0.0;
  for (const SolveReport& r : reports) {
    iterations += r.iterations;
    max_iterations = std::max(max_iterations, r.iterations);
    not_converged += r.converged ? 0 : 1;
    solve_seconds += r.seconds;
    max_solve = std::max(max_solve, r.seconds);
  }
  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = seq.rows[i].time;
  const testing::LapConsistency lap_dr = testing::ComputeLapConsistency(times, dr);
  const testing::LapConsistency lap = testing::ComputeLapConsistency(times, poses);
  state.counters["solves"] = static_cast<double>(reports.size());
  state.counters["iterations"] = iterations;
  state.counters["iter_per_solve"] = static_cast<double>(iterations) / reports.size();
  state.counters["max_iter"] = max_iterations;
  state.counters["not_converged"] = not_converged;
  state.counters["ms_per_solve"] = 1e3 * solve_seconds / reports.size();
  state.counters["max_solve_ms"] = 1e3 * max_solve;
  state.counters["final_solve_ms"] = 1e3 * reports.back().seconds;
  state.counters["peak_rss_MiB"] = PeakRssMiB();
  state.counters["lap_dr_rms"] = lap_dr.rms;
  state.counters["lap_rms"] = lap.rms;
  state.counters["lap_median"] = lap.median;
  state.counters["lap_p95"] = lap.p95;
}

BENCHMARK(BM_SmootherSeq1)
    ->ArgNames({"switches", "noise"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace wheelslam::backend
