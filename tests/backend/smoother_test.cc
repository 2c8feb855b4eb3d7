// The Smoother on a synthetic circuit with ground truth: the dead reckoning it starts from, the
// accuracy gain from closures, a false closure rejected, the update protocol (re-solve only
// when the closure set changes, lineage switches), covariances and argument checks.
#include "backend/smoother.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "backend/smoother_io.h"
#include "backend/trajectory_metrics.h"
#include "common/angles.h"
#include "common/portable_math.h"
#include "common/error.h"
#include "tests/backend/synthetic_circuit.h"

namespace wheelslam::backend {
namespace {

using testing::SyntheticCircuit;

// These tests exercise the graph machinery (fusion, keyframes, rejection, re-solves) with the
// closure model, whose constraints map one to one onto the synthetic closures; the revisit
// model has its own tests (revisit_model_test.cc).
BackendOptions ClosureModel() {
  BackendOptions options;
  options.constraint_model = ConstraintModel::kClosure;
  return options;
}

TEST(SmootherTest, DeadReckoningIsTheReferenceIntegration) {
  const SyntheticCircuit world(2, 1);
  const int n = static_cast<int>(world.rows.size()) - 7;
  const Smoother smoother(ClosureModel(), world.rows, n, world.initial_heading, 0.05,
                          common::DegToRad(0.05));
  ASSERT_EQ(static_cast<int>(smoother.dead_reckoning().size()), n);
  // frontend-reference.md, "Reference dead reckoning", written out once more (with the project's
  // portable sin/cos, which the front-end uses too).
  double north = 0, east = 0, h = world.initial_heading;
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      const common::DrRow& r = world.rows[i];
      const double phi = common::WrapOnce(h + r.heading_increment / 2);
      double s, c;
      common::PortableSinCos(phi, &s, &c);
      north += r.distance * c;
      east += r.distance * s;
      h = common::WrapOnce(h + r.heading_increment);
    }
    ASSERT_EQ(smoother.dead_reckoning()[i].north, north) << "row " << i;
    ASSERT_EQ(smoother.dead_reckoning()[i].east, east) << "row " << i;
    ASSERT_EQ(smoother.dead_reckoning()[i].heading, h) << "row " << i;
  }
}

/// Feeds the closures row by row as the front-end would (all closures up to the row).
Smoother RunOnline(const SyntheticCircuit& world, const BackendOptions& options,
                   const std::vector<common::LoopClosure>& closures, int* solves = nullptr) {
  const int n = static_cast<int>(world.rows.size());
  Smoother smoother(options, world.rows, n, world.initial_heading, 0.0, 0.0);
  std::vector<common::LoopClosure> lineage;
  size_t next = 0;
  int count = 0;
  for (int row = 0; row < n; ++row) {
    while (next < closures.size() && closures[next].row <= row) lineage.push_back(closures[next++]);
    count += smoother.Update(row, lineage) ? 1 : 0;
  }
  smoother.Finish(lineage);
  if (solves != nullptr) *solves = count;
  return smoother;
}

// The same online run, the smoother made with row 0 only and grown row by row (AddRow), as a
// streaming caller (pipeline/pipeline.h) drives it; Estimate() is the live pose of the newest row.
Smoother RunStreaming(const SyntheticCircuit& world, const BackendOptions& options,
                      const std::vector<common::LoopClosure>& closures,
                      std::vector<common::Pose2>* live = nullptr) {
  const int n = static_cast<int>(world.rows.size());
  Smoother smoother(options, world.rows, 1, world.initial_heading, 0.0, 0.0);
  std::vector<common::LoopClosure> lineage;
  size_t next = 0;
  for (int row = 0; row < n; ++row) {
    if (row > 0) smoother.AddRow(world.rows[row]);
    while (next < closures.size() && closures[next].row <= row) lineage.push_back(closures[next++]);
    smoother.Update(row, lineage);
    if (live != nullptr) live->push_back(smoother.Estimate(row));
  }
  smoother.Finish(lineage);
  return smoother;
}

bool SameBits(const common::Pose2& a, const common::Pose2& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(SmootherTest, GrownRowByRowEqualsMadeAtOnce) {
  for (const ConstraintModel model : {ConstraintModel::kClosure, ConstraintModel::kRevisit}) {
    const SyntheticCircuit world(3, 4);
    BackendOptions options = ClosureModel();
    options.constraint_model = model;
    const Smoother batch = RunOnline(world, options, world.closures);
    std::vector<common::Pose2> live;
    const Smoother grown = RunStreaming(world, options, world.closures, &live);
    ASSERT_EQ(grown.num_rows(), batch.num_rows());
    ASSERT_EQ(grown.poses().size(), batch.poses().size());
    for (size_t i = 0; i < batch.poses().size(); ++i) {
      ASSERT_TRUE(SameBits(grown.poses()[i], batch.poses()[i])) << "row " << i;
      ASSERT_TRUE(SameBits(grown.dead_reckoning()[i], batch.dead_reckoning()[i])) << "row " << i;
    }
    ASSERT_EQ(grown.solves().size(), batch.solves().size());
    for (size_t k = 0; k < batch.solves().size(); ++k) {
      EXPECT_EQ(grown.solves()[k].iterations, batch.solves()[k].iterations);
      EXPECT_EQ(grown.solves()[k].final_cost, batch.solves()[k].final_cost);
    }
    // The live estimate: the dead reckoning before the first closure, then closer to the truth
    // than the dead reckoning on the last lap.
    const int first = world.closures.front().row;
    for (int i = 0; i < first; ++i) ASSERT_TRUE(SameBits(live[i], batch.dead_reckoning()[i]));
    const int n = static_cast<int>(live.size());
    const std::vector<common::Pose2> live_tail(live.end() - world.rows_per_lap, live.end());
    const std::vector<common::Pose2> dr_tail(batch.dead_reckoning().end() - world.rows_per_lap,
                                             batch.dead_reckoning().end());
    const std::vector<common::Pose2> truth_tail(world.truth.begin() + (n - world.rows_per_lap),
                                                world.truth.end());
    EXPECT_LT(CompareTrajectories(live_tail, truth_tail).position_rmse,
              0.5 * CompareTrajectories(dr_tail, truth_tail).position_rmse);
  }
}

TEST(SmootherTest, ClosuresMakeTheTrajectoryMuchMoreAccurate) {
  for (uint64_t seed : {1, 2}) {
    const SyntheticCircuit world(4, seed);
    int solves = 0;
    const Smoother smoother = RunOnline(world, ClosureModel(), world.closures, &solves);
    ASSERT_EQ(smoother.poses().size(), world.truth.size());
    const TrajectoryError dr = CompareTrajectories(smoother.dead_reckoning(), world.truth);
    const TrajectoryError smoothed = CompareTrajectories(smoother.poses(), world.truth);
    EXPECT_GT(dr.position_rmse, 5.0) << "the test needs a drifting dead reckoning";
    EXPECT_LT(smoothed.position_rmse, 0.2 * dr.position_rmse) << "seed " << seed;
    EXPECT_LT(smoothed.heading_rmse, 0.5 * dr.heading_rmse) << "seed " << seed;
    // One re-solve per row that added a closure, then the final one.
    EXPECT_EQ(solves, static_cast<int>(world.closures.size()));
    EXPECT_EQ(smoother.solves().size(), world.closures.size() + 1);
    EXPECT_TRUE(smoother.solves().back().final);
    EXPECT_TRUE(smoother.solves().back().converged);
    for (const LoopReport& loop : smoother.loops()) EXPECT_FALSE(loop.rejected);
  }
}

TEST(OdometryTest, BiasJacobiansMatchPerturbedRows) {
  // d(composed pose)/d(bias) and /d(scale) against the chain of rows whose heading increments
  // are read as dphi - b d and distances as d (1 - s).
  const SyntheticCircuit world(1, 3);
  OdometryNoise noise;
  const auto chain = [&](double b, double s, int from, int to) {
    std::vector<common::DrRow> rows = world.rows;
    std::vector<UncertainPose2> increments(rows.size());
    for (size_t i = 1; i < rows.size(); ++i) {
      rows[i].heading_increment -= b * rows[i].distance;
      rows[i].distance *= 1.0 - s;
      increments[i] = RowIncrement(rows[i], noise);
    }
    const common::Pose2 p = ChainIncrements(increments, from, to).pose;
    return Eigen::Vector3d(p.north, p.east, p.heading);
  };
  for (const auto& [from, to] : {std::pair{0, 80}, std::pair{150, 230}, std::pair{250, 300}}) {
    const OdometryBiasJacobians j = ChainBiasJacobians(world.rows, from, to);
    const double h = 1e-6;
    const Eigen::Vector3d db = (chain(h, 0, from, to) - chain(-h, 0, from, to)) / (2 * h);
    const Eigen::Vector3d ds = (chain(0, h, from, to) - chain(0, -h, from, to)) / (2 * h);
    EXPECT_NEAR((j.heading_rate - db).norm(), 0.0, 1e-4 * db.norm()) << from << ".." << to;
    EXPECT_NEAR((j.scale - ds).norm(), 0.0, 1e-4 * ds.norm()) << from << ".." << to;
    double length = 0.0;
    for (int i = from + 1; i <= to; ++i) length += world.rows[i].distance;
    EXPECT_DOUBLE_EQ(j.length, length);
  }
}

TEST(SmootherTest, BiasStatesRecoverTheGyroBiasAndBendTheFirstLapTheRightWay) {
  // The circuit's DR has a constant gyro bias (2e-4 rad per 0.5 m row = 2.3 deg per 100 m)
  // plus white noise. With per-row noise alone the graph spreads each loop's misclosure as a
  // random walk; with a heading-drift state it finds the bias, and the first lap, which only
  // the later closures reach, takes the bias's quadratic shape.
  const double bias_per_row = 2e-4;
  for (uint64_t seed : {1, 2}) {
    const SyntheticCircuit world(3, seed, bias_per_row);
    BackendOptions off = ClosureModel();
    off.heading_drift_std_rad_per_m = off.distance_scale_std = 0.0;
    BackendOptions on = off;
    on.heading_drift_std_rad_per_m = common::DegToRad(5.0) / 100.0;
    on.distance_scale_std = 0.01;
    const Smoother without = RunOnline(world, off, world.closures);
    const Smoother with = RunOnline(world, on, world.closures);
    const double truth_rad_per_m = bias_per_row / 0.5;
    EXPECT_NEAR(with.heading_drift_rad_per_m(), truth_rad_per_m, 0.1 * truth_rad_per_m)
        << "seed " << seed;
    EXPECT_EQ(without.heading_drift_rad_per_m(), 0.0);
    const int lap = world.rows_per_lap;
    const std::vector<common::Pose2> truth(world.truth.begin(), world.truth.begin() + lap);
    const auto first_lap = [&](const Smoother& s) {
      return CompareTrajectories(
                 std::vector<common::Pose2>(s.poses().begin(), s.poses().begin() + lap), truth)
          .position_rmse;
    };
    EXPECT_LT(first_lap(with), 0.5 * first_lap(without)) << "seed " << seed;
    EXPECT_LT(CompareTrajectories(with.poses(), world.truth).position_rmse,
              CompareTrajectories(without.poses(), world.truth).position_rmse)
        << "seed " << seed;
  }
}

TEST(SmootherTest, SmoothedTrajectoryHasNoJumps) {
  const SyntheticCircuit world(3, 3);
  const Smoother smoother = RunOnline(world, ClosureModel(), world.closures);
  const auto& p = smoother.poses();
  for (size_t i = 1; i < p.size(); ++i) {
    const double step = std::hypot(p[i].north - p[i - 1].north, p[i].east - p[i - 1].east);
    ASSERT_NEAR(step, world.rows[i].distance, 0.05) << "row " << i;
    ASSERT_LT(std::abs(common::WrapAngle(p[i].heading - p[i - 1].heading -
                                         world.rows[i].heading_increment)),
              0.01)
        << "row " << i;
  }
}

TEST(SmootherTest, FalseClosureIsRejected) {
  const SyntheticCircuit world(4, 4);
  std::vector<common::LoopClosure> closures = world.closures;
  // Row 1500 (third lap) claimed to be at the first lap's row 150 + half a lap: the far side.
  const common::LoopClosure wrong{1500, 150 + world.rows_per_lap / 2, 0.5, 3};
  closures.push_back(wrong);
  std::sort(closures.begin(), closures.end(),
            [](const auto& a, const auto& b) { return a.row < b.row; });
  const Smoother smoother = RunOnline(world, ClosureModel(), closures);
  int false_pairs = 0;
  for (const LoopReport& loop : smoother.loops()) {
    const bool is_false =
        loop.closure.row == wrong.row && loop.closure.matched_row == wrong.matched_row;
    if (is_false) {
      ++false_pairs;
      EXPECT_TRUE(loop.rejected);
      EXPECT_EQ(loop.weight, 0.0);
      EXPECT_GT(loop.residual, 10.0);
    } else {
      EXPECT_FALSE(loop.rejected) << loop.closure.row;
    }
  }
  EXPECT_GT(false_pairs, 0);
  // loops.csv: a header and one line per closure, the false one flagged as rejected.
  std::ostringstream csv;
  WriteLoopsCsv(csv, smoother.closure_reports(), TimesOf(world.rows));
  std::istringstream lines(csv.str());
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("row,time,matched_row,matched_time,correlation,n_above,", 0), 0u);
  size_t count = 0, flagged = 0;
  while (std::getline(lines, line)) {
    ++count;
    if (line.rfind("1500,", 0) == 0) flagged += line.find(",rejected,") != std::string::npos;
  }
  EXPECT_EQ(count, closures.size());
  EXPECT_EQ(flagged, 1u);
  // loop_constraints.csv: one line per constraint.
  std::ostringstream constraints;
  WriteLoopConstraintsCsv(constraints, smoother.loops(), TimesOf(world.rows));
  const std::string text = constraints.str();
  EXPECT_EQ(static_cast<size_t>(std::count(text.begin(), text.end(), '\n')),
            smoother.loops().size() + 1);
  const SolveStatistics stats = SummarizeSolves(smoother.solves());
  EXPECT_EQ(stats.solves, static_cast<int>(smoother.solves().size()));
  EXPECT_EQ(stats.num_rejected, false_pairs);
  EXPECT_EQ(stats.num_loops, static_cast<int>(smoother.loops().size()));
  const Smoother clean = RunOnline(world, ClosureModel(), world.closures);
  EXPECT_NEAR(CompareTrajectories(smoother.poses(), world.truth).position_rmse,
              CompareTrajectories(clean.poses(), world.truth).position_rmse, 0.05);
}

// Windowed re-solves (backend.incremental.window_nodes) on a drive many windows long: the final solve is
// the batch minimum (within 5 cm of a single solve from the dead reckoning over the same
// closures), and a re-solve's free and held nodes stay bounded while the history grows.
BackendOptions Windowed() {
  BackendOptions options = ClosureModel();
  options.keyframe_spacing_rows = 20;  // 25 keyframes per 254 m lap
  options.incremental_window_nodes = 12;
  options.incremental_full_solve_nodes = 30;
  return options;
}

TEST(SmootherTest, WindowedResolvesEndAtTheBatchSolution) {
  const SyntheticCircuit world(8, 6);
  const Smoother incremental = RunOnline(world, Windowed(), world.closures);
  BackendOptions batch_options = Windowed();
  batch_options.solve_every_update = false;  // one solve at Finish(), from the dead reckoning
  const Smoother batch = RunOnline(world, batch_options, world.closures);
  ASSERT_EQ(incremental.poses().size(), batch.poses().size());
  double worst = 0.0;
  for (size_t i = 0; i < batch.poses().size(); ++i) {
    const common::Pose2& a = incremental.poses()[i];
    const common::Pose2& b = batch.poses()[i];
    worst = std::max(worst, std::hypot(a.north - b.north, a.east - b.east));
  }
  EXPECT_LT(worst, 0.05);
  // And the windowed run's live estimates were smoothed: better than DR on the last lap.
  const TrajectoryError dr = CompareTrajectories(incremental.dead_reckoning(), world.truth);
  const TrajectoryError smoothed = CompareTrajectories(incremental.poses(), world.truth);
  EXPECT_LT(smoothed.position_rmse, 0.2 * dr.position_rmse);
}

TEST(SmootherTest, FinalBatchCheckFindsTheSameMinimumAndLeavesTheOutput) {
  // backend.check_final_batch solves the final set again from the dead reckoning: on a drive
  // of windowed re-solves the two meet, and the output is bit for bit the one without it.
  const SyntheticCircuit world(8, 6);
  const Smoother plain = RunOnline(world, Windowed(), world.closures);
  BackendOptions checked_options = Windowed();
  checked_options.check_final_batch = true;
  const Smoother checked = RunOnline(world, checked_options, world.closures);
  EXPECT_EQ(plain.final_graph().batch_check_max_m, -1.0);
  EXPECT_GE(checked.final_graph().batch_check_max_m, 0.0);
  EXPECT_LT(checked.final_graph().batch_check_max_m, 0.05);
  // The costs of that problem at the output and at the scratch solution: positive, and equal
  // to far below the cost's own scale when both are its minimum.
  const FinalGraph& g = checked.final_graph();
  EXPECT_EQ(plain.final_graph().batch_check_cost, -1.0);
  EXPECT_GT(g.batch_check_cost, 0.0);
  EXPECT_GT(g.batch_check_output_cost, 0.0);
  EXPECT_NEAR(g.batch_check_output_cost, g.batch_check_cost, 1e-6 * g.batch_check_cost);
  ASSERT_EQ(plain.poses().size(), checked.poses().size());
  for (size_t i = 0; i < plain.poses().size(); ++i) {
    ASSERT_TRUE(SameBits(plain.poses()[i], checked.poses()[i])) << "row " << i;
  }
}

TEST(SmootherTest, WindowedResolvesTouchABoundedNumberOfNodes) {
  const SyntheticCircuit world(8, 7);
  BackendOptions options = Windowed();
  // With the default growth a re-solve frees all nodes each 25 % of growth: a few of them.
  {
    const Smoother periodic = RunOnline(world, options, world.closures);
    int full = 0;
    for (const SolveReport& s : periodic.solves()) {
      const bool beyond = s.row / options.keyframe_spacing_rows + 1 >
                          options.incremental_full_solve_nodes;
      full += !s.final && beyond && s.num_free_nodes == s.num_nodes - 1 ? 1 : 0;
    }
    EXPECT_GE(full, 3);   // 30 -> 200 keyframes: 1.25^k
    EXPECT_LE(full, 10);
  }
  options.incremental_full_solve_growth = 1e9;  // windowed only
  const Smoother smoother = RunOnline(world, options, world.closures);
  const int per_lap = world.rows_per_lap / options.keyframe_spacing_rows + 1;
  int windowed = 0, max_nodes = 0;
  for (size_t k = 0; k < smoother.solves().size(); ++k) {
    const SolveReport& s = smoother.solves()[k];
    if (s.final || k == 0) {  // the first re-solve has no solution to hold nodes at
      EXPECT_EQ(s.num_free_nodes, s.num_nodes - 1);  // all rows, node 0 fixed
      continue;
    }
    if (s.row / options.keyframe_spacing_rows + 1 <= options.incremental_full_solve_nodes) {
      EXPECT_EQ(s.num_free_nodes, s.num_nodes - 1) << "row " << s.row;
      continue;
    }
    ++windowed;
    // The window's keyframes and the newest row; held: its boundary and the first lap's nodes
    // the closures reach (they all match the first lap).
    EXPECT_LE(s.num_free_nodes, options.incremental_window_nodes + 1) << "row " << s.row;
    EXPECT_LE(s.num_nodes, s.num_free_nodes + 1 + per_lap) << "row " << s.row;
    max_nodes = std::max(max_nodes, s.num_nodes);
  }
  EXPECT_GT(windowed, 200);  // most re-solves (a closure every 10 rows from lap 2)
  // The history is 8 laps (200 keyframes); a re-solve saw a fraction of it.
  EXPECT_LT(max_nodes, smoother.solves().back().num_nodes / 4);
}

TEST(SmootherTest, ResolvesOnlyWhenTheClosureSetChanges) {
  const SyntheticCircuit world(3, 5);
  Smoother smoother(ClosureModel(), world.rows, static_cast<int>(world.rows.size()),
                    world.initial_heading, 0.05, common::DegToRad(0.05));
  const std::vector<common::LoopClosure> a(world.closures.begin(), world.closures.begin() + 5);
  std::vector<common::LoopClosure> b(world.closures.begin(), world.closures.begin() + 3);
  const int row = world.closures[8].row;
  EXPECT_FALSE(smoother.Update(row - 3, {}));  // nothing to smooth
  EXPECT_TRUE(smoother.Update(row - 2, a));    // new closures
  EXPECT_FALSE(smoother.Update(row - 1, a));   // same set
  EXPECT_TRUE(smoother.Update(row, b));        // lineage switch: fewer closures
  b.push_back(world.closures[7]);
  EXPECT_TRUE(smoother.Update(row + 1, b));  // another lineage
  EXPECT_EQ(smoother.solves().size(), 3u);
  EXPECT_EQ(smoother.solves()[1].row, row);
  EXPECT_EQ(smoother.solves()[1].num_loops, 3 * ClosureModel().constraint.pairs);
  smoother.Finish(b);
  EXPECT_EQ(smoother.loops().size(), 4u * ClosureModel().constraint.pairs);
  EXPECT_EQ(smoother.poses().size(), world.rows.size());
}

TEST(SmootherTest, NodePerRowAndKeyframesAgree) {
  const SyntheticCircuit world(3, 6);
  BackendOptions per_row = ClosureModel();
  per_row.keyframe_spacing_rows = 1;
  per_row.solve_every_update = false;
  BackendOptions keyframes = ClosureModel();
  keyframes.solve_every_update = false;
  const Smoother a = RunOnline(world, per_row, world.closures);
  const Smoother b = RunOnline(world, keyframes, world.closures);
  ASSERT_EQ(a.solves().size(), 1u);  // only the final solve
  EXPECT_LT(CompareTrajectories(b.poses(), a.poses()).position_rmse, 0.1);
}

TEST(SmootherTest, FusedLoopFactorsMatchSeparateOnes) {
  // Fusing the constraints between the same two nodes is exact for least squares, and the
  // robust treatment acts per constraint, so the trajectories agree with and without it.
  const SyntheticCircuit world(3, 10);
  BackendOptions fused = ClosureModel(), separate = ClosureModel();
  separate.fuse_loops = false;
  const Smoother a = RunOnline(world, fused, world.closures);
  const Smoother b = RunOnline(world, separate, world.closures);
  EXPECT_LT(CompareTrajectories(a.poses(), b.poses()).position_rmse, 1e-3);
  // The last re-solve (keyframes every 60 rows, a closure every 10): far fewer factors.
  const SolveReport& fused_report = a.solves()[a.solves().size() - 2];
  const SolveReport& separate_report = b.solves()[b.solves().size() - 2];
  EXPECT_EQ(fused_report.num_loops, separate_report.num_loops);
  EXPECT_LT(fused_report.num_loop_factors, fused_report.num_loops / 3);
  EXPECT_EQ(separate_report.num_loop_factors, separate_report.num_loops);
  for (PoseGraphOptions* g : {&fused.graph, &separate.graph}) {
    g->loop_loss = LossKind::kNone;
    g->reject_outliers = false;
  }
  fused.solve_every_update = separate.solve_every_update = false;
  const Smoother c = RunOnline(world, fused, world.closures);
  const Smoother d = RunOnline(world, separate, world.closures);
  EXPECT_LT(CompareTrajectories(c.poses(), d.poses()).position_rmse, 1e-6);
}

TEST(SmootherTest, ConsideredDistanceScaleWidensTheCovarianceWithoutMovingTheSolution) {
  // A uniformly scaled trajectory satisfies "same place" closures as well, so the graph hardly
  // observes a distance scale: as a consider parameter it stays 0 in the solve (the poses are
  // those without it) while its prior widens the covariance in proportion to the distance from
  // the start.
  const SyntheticCircuit world(2, 7);
  BackendOptions plain = ClosureModel();
  plain.compute_covariance = true;
  plain.distance_scale_std = 0.0;
  BackendOptions considered = plain;
  considered.distance_scale_std = 0.01;
  const Smoother a = RunOnline(world, plain, world.closures);
  const Smoother b = RunOnline(world, considered, world.closures);
  ASSERT_EQ(a.poses().size(), b.poses().size());
  for (size_t i = 0; i < a.poses().size(); ++i) {
    ASSERT_NEAR(a.poses()[i].north, b.poses()[i].north, 1e-9) << i;
    ASSERT_NEAR(a.poses()[i].east, b.poses()[i].east, 1e-9) << i;
  }
  // Far from the start (the circuit's far end, 130 m away) the position variance grows by
  // about (0.01 x 130 m)^2 = 1.7 m^2; next to the start hardly at all.
  int far = 0;
  for (int i = 0; i < world.rows_per_lap; ++i) {
    if (std::hypot(world.truth[i].north, world.truth[i].east) >
        std::hypot(world.truth[far].north, world.truth[far].east)) {
      far = i;
    }
  }
  const auto position_variance = [](const Smoother& s, int row) {
    return s.covariances()[row](0, 0) + s.covariances()[row](1, 1);
  };
  const double far_m = std::hypot(world.truth[far].north, world.truth[far].east);
  EXPECT_GT(position_variance(b, far) - position_variance(a, far), 0.5 * std::pow(0.01 * far_m, 2));
  EXPECT_LT(position_variance(b, 5) - position_variance(a, 5), 1e-3);
}

TEST(SmootherTest, PerRowCovariances) {
  const SyntheticCircuit world(2, 7);
  BackendOptions options = ClosureModel();
  options.compute_covariance = true;
  const Smoother smoother = RunOnline(world, options, world.closures);
  const auto& cov = smoother.covariances();
  ASSERT_EQ(cov.size(), world.rows.size());
  EXPECT_NEAR(cov[0].norm(), 0.0, 1e-12);
  for (size_t i = 1; i < cov.size(); ++i) {
    ASSERT_GT(cov[i](0, 0), 0.0) << i;
    ASSERT_GT(cov[i](2, 2), 0.0) << i;
    ASSERT_LT(cov[i].trace(), 100.0) << i;
  }
}

TEST(SmootherTest, TinyInputsWithoutClosuresGiveTheDeadReckoning) {
  const SyntheticCircuit world(1, 9);
  for (int n : {1, 2, 41, 100}) {
    Smoother smoother(ClosureModel(), world.rows, n, world.initial_heading, 0.0, 0.0);
    for (int row = 0; row < n; ++row) EXPECT_FALSE(smoother.Update(row, {}));
    smoother.Finish({});
    ASSERT_EQ(static_cast<int>(smoother.poses().size()), n);
    EXPECT_LT(CompareTrajectories(smoother.poses(), smoother.dead_reckoning()).position_rmse, 1e-9)
        << n;
    EXPECT_TRUE(smoother.loops().empty());
  }
}

TEST(SmootherTest, BadArguments) {
  const SyntheticCircuit world(2, 8);
  const int n = static_cast<int>(world.rows.size());
  EXPECT_THROW(Smoother(ClosureModel(), world.rows, n + 1, 0.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(Smoother(ClosureModel(), world.rows, n, 0.0, -0.1, 0.0), std::invalid_argument);
  BackendOptions bad = ClosureModel();
  bad.keyframe_spacing_rows = 0;
  EXPECT_THROW(Smoother(bad, world.rows, n, 0.0, 0.0, 0.0), common::ConfigError);
  Smoother smoother(ClosureModel(), world.rows, n, 0.0, 0.0, 0.0);
  EXPECT_THROW(smoother.Update(n, {}), std::invalid_argument);
  EXPECT_THROW(smoother.Update(500, {{600, 200, 0.5, 3}}), std::invalid_argument);  // future row
  EXPECT_THROW(smoother.Update(500, {{400, 450, 0.5, 3}}), std::invalid_argument);  // k >= i
}

}  // namespace
}  // namespace wheelslam::backend

namespace wheelslam::backend {
namespace {

// A drive localized in a prior map (SetPriorMap): the map is the first lap of one drive of the
// circuit, held at its true poses; the drive is another, two laps with its own DR errors,
// closing against the map's rows (where the front-end's particles would match its cells). Rows:
// padding to the keyframe grid, the map's, then the drive's.
struct MapAndDrive {
  std::vector<common::DrRow> rows;
  std::vector<common::Pose2> held;  ///< the map's poses (the padding at the first)
  std::vector<common::LoopClosure> closures;
  std::vector<common::Pose2> truth;  ///< the drive's
  int map_start = 0;                 ///< the map drive's first row
  int first_row = 0;
  std::vector<common::LoopClosure> map_closures;  ///< the map drive's own (between its laps)
  std::vector<common::Pose2> map_truth;
};

// `map_laps` of the map drive, held at the truth or (`map_at_truth` false) at its dead reckoning.
MapAndDrive MakeMapAndDrive(int map_laps = 1, bool map_at_truth = true) {
  const SyntheticCircuit map_world(map_laps, 11), drive_world(2, 12);
  MapAndDrive m;
  const int map_rows = static_cast<int>(map_world.rows.size());
  const int pad = (80 - map_rows % 80) % 80;
  m.rows.assign(pad, {0.0, 0.0, 0.0, 0.0});
  m.held.assign(pad, map_world.truth[0]);
  m.rows.insert(m.rows.end(), map_world.rows.begin(), map_world.rows.end());
  m.rows[pad].heading_increment = 0.0;
  m.map_start = pad;
  const std::vector<common::Pose2> map_poses =
      map_at_truth ? map_world.truth
                   : DeadReckon(map_world.rows, map_rows, map_world.initial_heading);
  m.held.insert(m.held.end(), map_poses.begin(), map_poses.end());
  m.first_row = static_cast<int>(m.rows.size());
  m.rows.insert(m.rows.end(), drive_world.rows.begin(), drive_world.rows.end());
  m.rows[m.first_row].heading_increment = 0.0;
  m.truth = drive_world.truth;
  // A closure every 10 rows from the drive's 100th row on, against the map's row at that place.
  const double step = 0.5;
  for (int i = 100; i < static_cast<int>(drive_world.rows.size()); i += 10) {
    const int k = static_cast<int>(std::round(std::fmod(i * step, map_world.lap_length_m) / step));
    if (k >= 99 && k < map_world.rows_per_lap + 1) {
      m.closures.push_back({m.first_row + i, pad + k, 0.8, 4});
    }
  }
  for (common::LoopClosure c : map_world.closures) {
    c.row += pad;
    c.matched_row += pad;
    m.map_closures.push_back(c);
  }
  m.map_truth = map_world.truth;
  return m;
}

// `joint`: SetJointMap with the map drive's closures.
Smoother RunInMap(const MapAndDrive& m, const UncertainPose2& start, bool joint = false) {
  const int n = static_cast<int>(m.rows.size());
  Smoother smoother(ClosureModel(), m.rows, n, 0.0, 0.0, 0.0);
  smoother.SetPriorMap(m.first_row, m.held, start, {m.map_start});
  if (joint) smoother.SetJointMap({m.map_closures, {}});
  std::vector<common::LoopClosure> lineage;
  size_t next = 0;
  for (int row = m.first_row; row < n; ++row) {
    while (next < m.closures.size() && m.closures[next].row <= row) {
      lineage.push_back(m.closures[next++]);
    }
    smoother.Update(row, lineage);
  }
  smoother.Finish(lineage);
  return smoother;
}

std::vector<common::Pose2> DriveRows(const std::vector<common::Pose2>& poses, int first_row) {
  return {poses.begin() + first_row, poses.end()};
}

TEST(SmootherPriorMapTest, TheMapIsHeldAndTheDriveFollowsItFromItsStartPrior) {
  const MapAndDrive m = MakeMapAndDrive();
  // The start 3 m and 3 deg off, its stds 5 m and 5 deg (in the start's own frame).
  UncertainPose2 start;
  start.pose = {m.truth[0].north + 2.1, m.truth[0].east - 2.1,
                m.truth[0].heading + common::DegToRad(3.0)};
  start.covariance.diagonal() << 25.0, 25.0, std::pow(common::DegToRad(5.0), 2);
  const Smoother smoother = RunInMap(m, start);
  for (int r = 0; r < m.first_row; ++r) {
    ASSERT_EQ(smoother.poses()[r].north, m.held[r].north) << "row " << r;
    ASSERT_EQ(smoother.poses()[r].heading, m.held[r].heading) << "row " << r;
  }
  const std::vector<common::Pose2> drive = DriveRows(smoother.poses(), m.first_row);
  const std::vector<common::Pose2> dr = DriveRows(smoother.dead_reckoning(), m.first_row);
  const TrajectoryError smoothed = CompareTrajectories(drive, m.truth);
  const TrajectoryError dead_reckoning = CompareTrajectories(dr, m.truth);
  EXPECT_GT(dead_reckoning.position_rmse, 3.0) << "the test needs a drifting dead reckoning";
  // Alone, the drive closes its second lap against its first.
  const SyntheticCircuit drive_world(2, 12);
  const TrajectoryError alone = CompareTrajectories(
      RunOnline(drive_world, ClosureModel(), drive_world.closures).poses(), m.truth);
  // Measured: 0.875 m in the map, 1.168 m alone, DR 8.1 m (the closure model's constraints,
  // which refine the match to whole rows, leave the second lap, half a row off the map's, 1-2
  // rows aside); on the map's own rows (the first lap after its first closure) within 0.25 m.
  EXPECT_LT(smoothed.position_rmse, 0.8 * alone.position_rmse)
      << smoothed.position_rmse << " m against " << alone.position_rmse << " m alone";
  for (size_t i = 150; i < 580; ++i) {
    ASSERT_LT(std::hypot(drive[i].north - m.truth[i].north, drive[i].east - m.truth[i].east), 0.25)
        << "row " << i;
  }
  // The start moved towards where the map says it is (3 m off; measured 0.91 m after).
  EXPECT_LT(std::hypot(drive[0].north - m.truth[0].north, drive[0].east - m.truth[0].east), 1.2);
  for (const LoopReport& loop : smoother.loops()) {
    EXPECT_LT(loop.from_row, m.first_row);  // every constraint against the map
    EXPECT_FALSE(loop.rejected);
  }
}

TEST(SmootherPriorMapTest, AStartKnownExactlyIsHeldThere) {
  const MapAndDrive m = MakeMapAndDrive();
  UncertainPose2 start;
  start.pose = m.truth[0];
  const Smoother smoother = RunInMap(m, start);
  EXPECT_EQ(smoother.poses()[m.first_row].north, m.truth[0].north);
  EXPECT_EQ(smoother.poses()[m.first_row].east, m.truth[0].east);
  const std::vector<common::Pose2> drive = DriveRows(smoother.poses(), m.first_row);
  for (size_t i = 0; i < 580; ++i) {
    ASSERT_LT(std::hypot(drive[i].north - m.truth[i].north, drive[i].east - m.truth[i].east), 0.25)
        << "row " << i;
  }
}

TEST(SmootherPriorMapTest, TheMapComesFirstOnTheKeyframeGrid) {
  const MapAndDrive m = MakeMapAndDrive();
  Smoother smoother(ClosureModel(), m.rows, static_cast<int>(m.rows.size()), 0.0, 0.0, 0.0);
  UncertainPose2 start;
  std::vector<common::Pose2> short_by_one(m.held.begin(), m.held.end() - 1);
  EXPECT_THROW(smoother.SetPriorMap(m.first_row, short_by_one, start, {m.map_start}),
               std::invalid_argument);
  EXPECT_THROW(smoother.SetPriorMap(m.first_row, m.held, start, {m.first_row}),
               std::invalid_argument);  // a map drive must start before the drive
  std::vector<common::Pose2> one_more = m.held;
  one_more.push_back(m.held.back());
  EXPECT_THROW(smoother.SetPriorMap(m.first_row + 1, one_more, start, {m.map_start}),
               std::invalid_argument);
  smoother.Update(m.first_row + 5, {});
  EXPECT_THROW(smoother.SetPriorMap(m.first_row, m.held, start, {m.map_start}),
               std::invalid_argument);
}

// Joint smoothing (SetJointMap): the map is a drive of two laps that was never smoothed (held at
// its dead reckoning, several metres off), with its own closures between its laps; the drive
// closes against its first lap. Held, the map misleads the drive; joint, the map's own closures
// and the drive's straighten both.
TEST(SmootherJointMapTest, TheMapsOwnClosuresAndTheDrivesCorrectTheMapAndTheDrive) {
  const MapAndDrive m = MakeMapAndDrive(2, /*map_at_truth=*/false);
  UncertainPose2 start;
  start.pose = m.truth[0];
  start.covariance.diagonal() << 1.0, 1.0, std::pow(common::DegToRad(1.0), 2);
  const Smoother held = RunInMap(m, start);
  const Smoother joint = RunInMap(m, start, /*joint=*/true);
  const auto map_rows = [&](const Smoother& s) {
    return std::vector<common::Pose2>(s.poses().begin() + m.map_start,
                                      s.poses().begin() + m.first_row);
  };
  const double map_held = CompareTrajectories(map_rows(held), m.map_truth).position_rmse;
  const double map_joint = CompareTrajectories(map_rows(joint), m.map_truth).position_rmse;
  const double drive_held =
      CompareTrajectories(DriveRows(held.poses(), m.first_row), m.truth).position_rmse;
  const double drive_joint =
      CompareTrajectories(DriveRows(joint.poses(), m.first_row), m.truth).position_rmse;
  EXPECT_GT(map_held, 3.0) << "the test needs a map off the truth";
  EXPECT_LT(map_joint, 0.25 * map_held) << map_joint << " m against " << map_held << " m held";
  EXPECT_LT(drive_joint, 0.5 * drive_held) << drive_joint << " m against " << drive_held << " m";
  // The gauge: the map's first row stays where the map had it (its frame is the outputs').
  EXPECT_EQ(joint.poses()[m.map_start].north, m.held[m.map_start].north);
  EXPECT_EQ(joint.poses()[m.map_start].heading, m.held[m.map_start].heading);
  // The map's closures are loops of the final graph, and no odometry crosses the seam.
  int map_loops = 0;
  for (const LoopReport& loop : joint.loops()) map_loops += loop.to_row < m.first_row ? 1 : 0;
  EXPECT_GT(map_loops, 0);
  const FinalGraph& graph = joint.final_graph();
  for (const common::RelativePoseConstraint& e : graph.graph.edges) {
    if (e.is_loop) continue;
    const int a = graph.node_rows[e.from], b = graph.node_rows[e.to];
    EXPECT_FALSE(a < m.first_row && b >= m.first_row) << "odometry from row " << a << " to " << b;
  }
}

// Two map drives, each its own heading-rate bias (one twice the other's) and its own closures,
// the second held at its start (a zero start covariance); the drive closes against the first.
// (Finish alone: the joint final solve.)
TEST(SmootherJointMapTest, EachMapDriveHasItsOwnBiasStateAndStart) {
  const SyntheticCircuit a(2, 11), b(2, 13, 4e-4), drive_world(2, 12);
  const int na = static_cast<int>(a.rows.size()), nb = static_cast<int>(b.rows.size());
  const int pad = (80 - (na + nb) % 80) % 80;
  std::vector<common::DrRow> rows(pad, {0.0, 0.0, 0.0, 0.0});
  std::vector<common::Pose2> held(pad, a.truth[0]);
  std::vector<common::LoopClosure> map_closures;
  for (const SyntheticCircuit* m : {&a, &b}) {
    const int start = static_cast<int>(rows.size());
    rows.insert(rows.end(), m->rows.begin(), m->rows.end());
    rows[start].heading_increment = 0.0;
    const std::vector<common::Pose2> dr =
        DeadReckon(m->rows, static_cast<int>(m->rows.size()), m->initial_heading);
    held.insert(held.end(), dr.begin(), dr.end());
    for (common::LoopClosure c : m->closures) {
      c.row += start;
      c.matched_row += start;
      map_closures.push_back(c);
    }
  }
  const int first_row = static_cast<int>(rows.size());
  rows.insert(rows.end(), drive_world.rows.begin(), drive_world.rows.end());
  rows[first_row].heading_increment = 0.0;
  std::vector<common::LoopClosure> lineage;
  for (int i = 100; i < static_cast<int>(drive_world.rows.size()); i += 10) {
    const int k = static_cast<int>(std::round(std::fmod(i * 0.5, a.lap_length_m) / 0.5));
    if (k >= 99 && k <= a.rows_per_lap) lineage.push_back({first_row + i, pad + k, 0.8, 4});
  }
  const int n = static_cast<int>(rows.size());
  Smoother smoother(ClosureModel(), rows, n, 0.0, 0.0, 0.0);
  UncertainPose2 start{drive_world.truth[0], Eigen::Matrix3d::Zero()};
  start.covariance.diagonal() << 1.0, 1.0, std::pow(common::DegToRad(1.0), 2);
  smoother.SetPriorMap(first_row, held, start, {pad, pad + na});
  smoother.SetJointMap({map_closures, {{b.truth[0], Eigen::Matrix3d::Zero()}}});
  smoother.Finish(lineage);
  const auto rmse = [&](int begin, int count, const std::vector<common::Pose2>& truth,
                        const std::vector<common::Pose2>& poses) {
    return CompareTrajectories({poses.begin() + begin, poses.begin() + begin + count}, truth)
        .position_rmse;
  };
  for (const auto& [begin, m] : {std::pair<int, const SyntheticCircuit*>{pad, &a},
                                 std::pair<int, const SyntheticCircuit*>{pad + na, &b}}) {
    const double before = rmse(begin, static_cast<int>(m->rows.size()), m->truth, held);
    const double after = rmse(begin, static_cast<int>(m->rows.size()), m->truth, smoother.poses());
    EXPECT_GT(before, 3.0) << "row " << begin << ": the test needs a map drive off the truth";
    EXPECT_LT(after, 0.2 * before) << "row " << begin << ": " << after << " m against " << before;
  }
  // The second map drive's start is held; the first's row 0 is the gauge.
  EXPECT_EQ(smoother.poses()[pad + na].north, b.truth[0].north);
  EXPECT_EQ(smoother.poses()[pad + na].heading, b.truth[0].heading);
  EXPECT_EQ(smoother.poses()[pad].east, held[pad].east);
  EXPECT_EQ(nb, static_cast<int>(b.truth.size()));
  // Each map drive's own heading-rate bias, read off the exported odometry edges (their heading
  // is the rows' heading increments less c times the distance): a's and b's differ.
  const FinalGraph& graph = smoother.final_graph();
  std::vector<double> drift_a, drift_b;
  for (const common::RelativePoseConstraint& e : graph.graph.edges) {
    const int r0 = graph.node_rows[e.from], r1 = graph.node_rows[e.to];
    if (e.is_loop || r1 != r0 + 20 || r1 >= first_row) continue;
    double heading = 0.0, distance = 0.0;
    for (int r = r0 + 1; r <= r1; ++r) {
      heading += rows[r].heading_increment;
      distance += rows[r].distance;
    }
    (r0 < pad + na ? drift_a : drift_b).push_back((heading - e.measurement.heading) / distance);
  }
  ASSERT_FALSE(drift_a.empty());
  ASSERT_FALSE(drift_b.empty());
  EXPECT_NEAR(drift_a.front(), drift_a.back(), 1e-12);
  EXPECT_NEAR(drift_b.front(), drift_b.back(), 1e-12);
  // Measured: 2.06e-4 and 4.13e-4 rad/m (the gyro biases 4e-4 and 8e-4 rad/m, halved by the
  // bias prior); one state for both: the same value.
  EXPECT_GT(drift_a.front(), 0.0);
  EXPECT_NEAR(drift_b.front() / drift_a.front(), 2.0, 0.4);
}

TEST(SmootherJointMapTest, BadArguments) {
  const MapAndDrive m = MakeMapAndDrive(2, /*map_at_truth=*/false);
  const int n = static_cast<int>(m.rows.size());
  Smoother without_map(ClosureModel(), m.rows, n, 0.0, 0.0, 0.0);
  EXPECT_THROW(without_map.SetJointMap({m.map_closures, {}}), std::invalid_argument);
  Smoother smoother(ClosureModel(), m.rows, n, 0.0, 0.0, 0.0);
  smoother.SetPriorMap(m.first_row, m.held, {m.truth[0], Eigen::Matrix3d::Zero()}, {m.map_start});
  EXPECT_THROW(smoother.SetJointMap({m.map_closures, {UncertainPose2()}}), std::invalid_argument);
  std::vector<common::LoopClosure> into_the_drive = m.map_closures;
  into_the_drive.back().row = m.first_row + 1;
  EXPECT_THROW(smoother.SetJointMap({into_the_drive, {}}), std::invalid_argument);
}

}  // namespace
}  // namespace wheelslam::backend
