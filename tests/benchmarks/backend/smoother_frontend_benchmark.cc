// The whole online pipeline on Seq. 1 (5848 rows, initial heading 27.58 deg, the reference's
// front-end parameters): the particle filter (frontend/) row by row and, after every row, the
// Smoother updated with the current best particle's lineage closures, as `wheelslam run` does.
// Reports the time of each side, solves, iterations, peak memory, and the lap consistency of
// DR, filter, best particle and smoothed trajectories. Built only when the front-end target
// exists (backend/ itself never includes frontend/). Args: particles, seed.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <fstream>

#include "backend/smoother.h"
#include "common/angles.h"
#include "common/dr_io.h"
#include "frontend/particle_filter.h"
#include "tests/backend/lap_consistency.h"
#include "tests/backend/seq1_data.h"

namespace wheelslam::backend {
namespace {

void BM_FrontendAndSmootherSeq1(benchmark::State& state) {
  if (!testing::Seq1Available()) {
    state.SkipWithError(("shared data absent: " + testing::Seq1Dir()).c_str());
    return;
  }
  const common::DrSequence seq = common::ReadDrFile(testing::Seq1Dir() + "/wheel-ins_DR.bin");
  const int n = static_cast<int>(seq.rows.size() * 0.5);
  frontend::FrontendOptions front;
  front.particles = static_cast<int>(state.range(0));
  front.seed = static_cast<uint64_t>(state.range(1));
  front.threads = 1;
  front.initial_heading = common::DegToRad(27.58);
  double front_seconds = 0.0, back_seconds = 0.0;
  int solves = 0;
  std::vector<common::Pose2> filter_poses(n), best_poses, smoothed, dr;
  std::vector<SolveReport> reports;
  size_t closures = 0;
  for (auto _ : state) {
    front_seconds = back_seconds = 0.0;
    solves = 0;
    frontend::ParticleFilter filter(front);
    Smoother smoother(BackendOptions(), seq.rows, n, front.initial_heading,
                      front.motion.distance_std_ratio, front.motion.heading_increment_std);
    std::vector<common::LoopClosure> lineage;
    uint64_t lineage_id = ~0ULL;
    for (int row = 0; row < n; ++row) {
      const auto t0 = std::chrono::steady_clock::now();
      filter.Step(seq.rows[row]);
      filter_poses[row] = filter.WeightedMean();
      const int best = filter.BestParticle();
      if (filter.ClosureHistoryId(best) != lineage_id) {
        lineage_id = filter.ClosureHistoryId(best);
        lineage = filter.LineageClosures(best);
      }
      const auto t1 = std::chrono::steady_clock::now();
      solves += smoother.Update(row, lineage) ? 1 : 0;
      const auto t2 = std::chrono::steady_clock::now();
      front_seconds += std::chrono::duration<double>(t1 - t0).count();
      back_seconds += std::chrono::duration<double>(t2 - t1).count();
    }
    const auto t0 = std::chrono::steady_clock::now();
    smoother.Finish(lineage);
    back_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.PauseTiming();
    best_poses = filter.ReplayLineage(filter.BestParticle()).poses;
    smoothed = smoother.poses();
    dr = smoother.dead_reckoning();
    reports = smoother.solves();
    closures = lineage.size();
    state.ResumeTiming();
  }
  int iterations = 0, not_converged = 0;
  for (const SolveReport& r : reports) {
    iterations += r.iterations;
    not_converged += r.converged ? 0 : 1;
  }
  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = seq.rows[i].time;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["front_s"] = front_seconds;
  state.counters["back_s"] = back_seconds;
  state.counters["best_closures"] = static_cast<double>(closures);
  state.counters["solves"] = static_cast<double>(reports.size());
  state.counters["iterations"] = iterations;
  state.counters["not_converged"] = not_converged;
  state.counters["ms_per_solve"] = 1e3 * back_seconds / reports.size();
  state.counters["peak_rss_MiB"] = usage.ru_maxrss / 1024.0;
  state.counters["lap_dr"] = testing::ComputeLapConsistency(times, dr).rms;
  state.counters["lap_filter"] = testing::ComputeLapConsistency(times, filter_poses).rms;
  state.counters["lap_best"] = testing::ComputeLapConsistency(times, best_poses).rms;
  state.counters["lap_smoothed"] = testing::ComputeLapConsistency(times, smoothed).rms;
}

BENCHMARK(BM_FrontendAndSmootherSeq1)
    ->ArgNames({"particles", "seed"})
    ->Args({100, 1})
    ->Args({100, 2})
    ->Args({100, 3})
    ->Args({100, 4})
    ->Args({100, 5})
    ->Args({100, 6})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace wheelslam::backend
