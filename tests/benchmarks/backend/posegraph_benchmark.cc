// Standard 2D pose graphs (../shared/data/posegraph, from OpenSLAM vertigo): solve time,
// iterations, convergence and, where ground truth exists, position RMSE both as solved (the first
// pose fixed, as the file's frame and the ground truth share it) and after a rigid SE(2)
// alignment. Manhattan is also spoiled with 10 and 100 random false loops (Vertigo's recipe,
// seeded) and solved with the defaults, plain least squares and Cauchy.
#include <benchmark/benchmark.h>

#include <fstream>
#include <string>

#include "backend/false_loops.h"
#include "backend/g2o_io.h"
#include "backend/pose_graph.h"
#include "backend/trajectory_metrics.h"

namespace wheelslam::backend {
namespace {

std::string DataPath(const std::string& name) {
  return std::string(WHEELSLAM_SHARED_DATA) + "/posegraph/" + name;
}

enum Variant { kDefault = 0, kLeastSquares = 1, kCauchy = 2 };

PoseGraphOptions OptionsFor(int variant) {
  PoseGraphOptions options;
  if (variant == kLeastSquares) {
    options.loop_loss = LossKind::kNone;
    options.reject_outliers = false;
  } else if (variant == kCauchy) {
    options.loop_loss = LossKind::kCauchy;
    options.loop_loss_scale = 1.0;
    options.graduated = false;
    options.reject_outliers = false;
  }
  return options;
}

/// args: false loops, seed, variant.
void SolveGraph(benchmark::State& state, const std::string& file, const std::string& truth_file) {
  if (!std::ifstream(DataPath(file)).good()) {
    state.SkipWithError(("shared data absent: " + DataPath(file)).c_str());
    return;
  }
  G2oGraph graph = ReadG2oFile(DataPath(file));
  std::vector<common::Pose2> truth;
  if (!truth_file.empty()) truth = ReadGroundTruthPoses(DataPath(truth_file), graph);
  AddRandomFalseLoops(&graph, static_cast<int>(state.range(0)), state.range(1));
  const PoseGraphOptions options = OptionsFor(static_cast<int>(state.range(2)));
  PoseGraphSummary summary;
  std::vector<common::Pose2> solution;
  for (auto _ : state) {
    PoseGraph pose_graph(options);
    for (const auto& p : graph.poses) pose_graph.AddNode(p);
    for (const auto& e : graph.edges) pose_graph.AddConstraint(e);
    summary = pose_graph.Solve();
    state.PauseTiming();
    solution = pose_graph.poses();
    state.ResumeTiming();
  }
  state.counters["iterations"] = summary.iterations;
  state.counters["converged"] = summary.converged;
  state.counters["final_cost"] = summary.final_cost;
  state.counters["rejected"] = summary.num_rejected;
  state.counters["solve_s"] = summary.seconds;
  if (!truth.empty()) {
    state.counters["rmse_m"] = CompareTrajectories(solution, truth).position_rmse;
    state.counters["rmse_aligned_m"] =
        CompareTrajectories(solution, truth, AlignSE2(solution, truth)).position_rmse;
  }
}

void BM_Manhattan(benchmark::State& state) {
  SolveGraph(state, "manhattanOlson3500.g2o", "manhattanOlson3500_groundtruth_nodes.dat");
}
void BM_RingCity(benchmark::State& state) {
  SolveGraph(state, "ringCity.g2o", "ringCity_groundtruth_poses.txt");
}
void BM_Intel(benchmark::State& state) { SolveGraph(state, "intel.g2o", ""); }
void BM_City10000(benchmark::State& state) { SolveGraph(state, "city10000.g2o", ""); }

void ManhattanArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"false_loops", "seed", "variant"});
  b->Args({0, 1, kDefault});
  for (int variant : {kDefault, kLeastSquares, kCauchy}) {
    for (int n : {10, 100}) {
      for (int seed = 1; seed <= (variant == kDefault ? 5 : 1); ++seed) b->Args({n, seed, variant});
    }
  }
}

BENCHMARK(BM_Manhattan)->Apply(ManhattanArgs)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RingCity)
    ->ArgNames({"false_loops", "seed", "variant"})
    ->Args({0, 1, kDefault})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Intel)
    ->ArgNames({"false_loops", "seed", "variant"})
    ->Args({0, 1, kDefault})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_City10000)
    ->ArgNames({"false_loops", "seed", "variant"})
    ->Args({0, 1, kDefault})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace wheelslam::backend
