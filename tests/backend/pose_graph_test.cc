// The pose graph on synthetic worlds with ground truth: a noisy square driven twice, improved
// by correct loop closures; a false closure rejected or down-weighted; covariances; bad input.
#include "backend/pose_graph.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "backend/trajectory_metrics.h"
#include "common/angles.h"
#include "common/error.h"
#include "common/random.h"

namespace wheelslam::backend {
namespace {

using common::Pose2;

/// A 10 m square driven `laps` times with a pose every metre (turning 90 deg at the corners),
/// odometry with noise, and loop closures between the same places on consecutive laps.
struct SquareWorld {
  std::vector<Pose2> truth;
  std::vector<common::RelativePoseConstraint> odometry;
  std::vector<common::RelativePoseConstraint> loops;
  std::vector<Pose2> dead_reckoning;

  SquareWorld(int laps, uint64_t seed, double sigma_xy = 0.05, double sigma_theta = 0.02) {
    common::Rng rng(seed);
    const int per_lap = 40;
    Pose2 p{0.0, 0.0, 0.0};
    for (int i = 0; i < laps * per_lap; ++i) {
      truth.push_back(p);
      const bool corner = (i + 1) % 10 == 0;
      p = common::Compose(p, {1.0, 0.0, corner ? common::kPi / 2 : 0.0});
    }
    Eigen::Matrix3d odo_info = Eigen::Matrix3d::Zero();
    odo_info.diagonal() << 1 / (sigma_xy * sigma_xy), 1 / (sigma_xy * sigma_xy),
        1 / (sigma_theta * sigma_theta);
    dead_reckoning.push_back(truth[0]);
    for (size_t i = 1; i < truth.size(); ++i) {
      Pose2 z = common::Between(truth[i - 1], truth[i]);
      z.north += sigma_xy * rng.Normal();
      z.east += sigma_xy * rng.Normal();
      z.heading += sigma_theta * rng.Normal();
      odometry.push_back({static_cast<int>(i - 1), static_cast<int>(i), z, odo_info, false});
      dead_reckoning.push_back(common::Compose(dead_reckoning.back(), z));
    }
    Eigen::Matrix3d loop_info = Eigen::Matrix3d::Zero();
    loop_info.diagonal() << 1 / 0.01, 1 / 0.01, 1 / 0.0004;  // 0.1 m, 0.02 rad
    for (size_t i = per_lap; i < truth.size(); i += 5) {
      Pose2 z = common::Between(truth[i - per_lap], truth[i]);
      z.north += 0.1 * rng.Normal();
      z.east += 0.1 * rng.Normal();
      z.heading += 0.02 * rng.Normal();
      loops.push_back({static_cast<int>(i - per_lap), static_cast<int>(i), z, loop_info, true});
    }
  }

  PoseGraph Build(const PoseGraphOptions& options, bool with_loops) const {
    PoseGraph graph(options);
    for (const Pose2& p : dead_reckoning) graph.AddNode(p);
    for (const auto& c : odometry) graph.AddConstraint(c);
    if (with_loops) {
      for (const auto& c : loops) graph.AddConstraint(c);
    }
    return graph;
  }
};

double PositionRmse(const std::vector<Pose2>& estimate, const std::vector<Pose2>& truth) {
  return CompareTrajectories(estimate, truth).position_rmse;
}

TEST(PoseGraphTest, CorrectClosuresImproveANoisySquare) {
  for (uint64_t seed : {1, 2, 3}) {
    const SquareWorld world(3, seed);
    const double dr_rmse = PositionRmse(world.dead_reckoning, world.truth);
    PoseGraph graph = world.Build(PoseGraphOptions(), true);
    const PoseGraphSummary summary = graph.Solve();
    EXPECT_TRUE(summary.converged) << summary.message;
    EXPECT_LT(summary.final_cost, summary.initial_cost);
    EXPECT_EQ(summary.num_rejected, 0);
    const double rmse = PositionRmse(graph.poses(), world.truth);
    EXPECT_LT(rmse, 0.5 * dr_rmse) << "seed " << seed << ": DR " << dr_rmse;
    // With only true loops the robust default must match plain least squares.
    PoseGraphOptions plain;
    plain.loop_loss = LossKind::kNone;
    plain.reject_outliers = false;
    PoseGraph least_squares = world.Build(plain, true);
    least_squares.Solve();
    EXPECT_NEAR(rmse, PositionRmse(least_squares.poses(), world.truth), 0.01) << "seed " << seed;
    // The first node is the gauge: it does not move.
    EXPECT_DOUBLE_EQ(graph.pose(0).north, world.dead_reckoning[0].north);
    EXPECT_DOUBLE_EQ(graph.pose(0).heading, world.dead_reckoning[0].heading);
  }
}

TEST(PoseGraphTest, OdometryAloneKeepsTheDeadReckoning) {
  const SquareWorld world(2, 4);
  PoseGraph graph = world.Build(PoseGraphOptions(), false);
  const PoseGraphSummary summary = graph.Solve();
  EXPECT_NEAR(summary.final_cost, 0.0, 1e-12);
  EXPECT_NEAR(PositionRmse(graph.poses(), world.dead_reckoning), 0.0, 1e-9);
}

common::RelativePoseConstraint FalseClosure(const SquareWorld& world) {
  // Claims that a corner (node 9) and the middle of the opposite side (node 65) coincide.
  common::RelativePoseConstraint c = world.loops.front();
  c.from = 9;
  c.to = 65;
  c.measurement = {0.0, 0.0, 0.0};
  return c;
}

TEST(PoseGraphTest, FalseClosureIsRejectedByDefault) {
  const SquareWorld world(3, 5);
  PoseGraph clean = world.Build(PoseGraphOptions(), true);
  clean.Solve();
  const double clean_rmse = PositionRmse(clean.poses(), world.truth);

  PoseGraph graph = world.Build(PoseGraphOptions(), true);
  const int false_index = graph.AddConstraint(FalseClosure(world));
  const PoseGraphSummary summary = graph.Solve();
  EXPECT_TRUE(graph.results()[false_index].rejected);
  EXPECT_EQ(graph.results()[false_index].weight, 0.0);
  EXPECT_EQ(summary.num_rejected, 1);
  for (int k = 0; k < graph.num_constraints(); ++k) {
    if (k != false_index) {
      EXPECT_FALSE(graph.results()[k].rejected) << "constraint " << k;
    }
  }
  EXPECT_NEAR(PositionRmse(graph.poses(), world.truth), clean_rmse, 0.01);

  // Without the robust treatment the same closure wrecks the solution.
  PoseGraphOptions plain;
  plain.loop_loss = LossKind::kNone;
  plain.reject_outliers = false;
  PoseGraph naive = world.Build(plain, true);
  naive.AddConstraint(FalseClosure(world));
  naive.Solve();
  EXPECT_GT(PositionRmse(naive.poses(), world.truth), 3.0 * clean_rmse + 0.2);
}

TEST(PoseGraphTest, EachLossDownWeightsTheFalseClosureWithoutRejection) {
  const SquareWorld world(3, 6);
  for (LossKind kind : {LossKind::kHuber, LossKind::kCauchy, LossKind::kDcs}) {
    PoseGraphOptions options;
    options.loop_loss = kind;
    options.reject_outliers = false;
    PoseGraph graph = world.Build(options, true);
    const int false_index = graph.AddConstraint(FalseClosure(world));
    graph.Solve();
    const ConstraintResult& r = graph.results()[false_index];
    EXPECT_FALSE(r.rejected);
    EXPECT_LT(r.weight, 0.1) << LossKindName(kind);
    EXPECT_GT(r.chi2, 100.0) << LossKindName(kind);
  }
}

TEST(PoseGraphTest, PreviouslyRejectedLoopComesBackWhenConsistent) {
  // A true loop marked rejected (as by an earlier solve): the other loops pull the graph into
  // agreement with it, so it is taken back.
  const SquareWorld world(3, 7);
  PoseGraph graph = world.Build(PoseGraphOptions(), false);
  for (size_t i = 0; i < world.loops.size(); ++i) {
    if (i != 2) graph.AddConstraint(world.loops[i]);
  }
  const int k = graph.AddConstraint(world.loops[2], /*rejected=*/true);
  graph.Solve();
  EXPECT_FALSE(graph.results()[k].rejected);
  EXPECT_GT(graph.results()[k].weight, 0.0);
}

TEST(PoseGraphTest, GraduatedSolveRecoversFromALargeDrift) {
  // Heading noise large enough that the dead reckoning is far off at the closures: a bounded
  // loss applied at its final scale from the start would switch true closures off.
  const SquareWorld world(3, 8, 0.05, 0.05);
  PoseGraphOptions options;
  PoseGraph graph = world.Build(options, true);
  const PoseGraphSummary summary = graph.Solve();
  EXPECT_GT(summary.stages, 1);
  EXPECT_EQ(summary.num_rejected, 0);
  const double rmse = PositionRmse(graph.poses(), world.truth);
  EXPECT_LT(rmse, 0.5 * PositionRmse(world.dead_reckoning, world.truth));
}

TEST(PoseGraphTest, OutputIsTheMinimumOfTheLoopsItKeeps) {
  // One solve-and-reject round only, and no robust loss: the false closure bends the first
  // solve and is rejected after it (with the true loops it bent beyond the gate), when no
  // round is left. The output must still be the minimum of the loops it keeps (one more
  // solve): the same as a graph of only those.
  const SquareWorld world(3, 5);
  PoseGraphOptions options;
  options.loop_loss = LossKind::kNone;
  options.max_rejection_rounds = 1;
  options.function_tolerance = 1e-12;
  PoseGraph graph = world.Build(options, true);
  const int false_index = graph.AddConstraint(FalseClosure(world));
  graph.Solve();
  ASSERT_TRUE(graph.results()[false_index].rejected);
  PoseGraphOptions fixed_set = options;
  fixed_set.reject_outliers = false;
  PoseGraph kept = world.Build(fixed_set, false);
  const int first_loop = static_cast<int>(world.odometry.size());
  for (size_t i = 0; i < world.loops.size(); ++i) {
    if (!graph.results()[first_loop + static_cast<int>(i)].rejected) {
      kept.AddConstraint(world.loops[i]);
    }
  }
  kept.Solve();
  double worst = 0.0;
  for (int i = 0; i < kept.num_nodes(); ++i) {
    worst = std::max(worst, std::hypot(graph.pose(i).north - kept.pose(i).north,
                                       graph.pose(i).east - kept.pose(i).east));
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(PoseGraphTest, LinearInitializationUndoesALargeHeadingDrift) {
  // Heading noise 0.06 rad per metre: the dead reckoning turns by tens of degrees over the
  // laps. The linear approximation (headings, then positions) lands next to the truth, and the
  // non-linear solve from it at least as well as from the dead reckoning.
  const SquareWorld world(4, 11, 0.05, 0.06);
  PoseGraphOptions options;
  PoseGraph from_dr = world.Build(options, true);
  from_dr.Solve();
  PoseGraph linear = world.Build(options, true);
  linear.InitializeLinear();
  const double dr_rmse = PositionRmse(world.dead_reckoning, world.truth);
  const double linear_rmse = PositionRmse(linear.poses(), world.truth);
  EXPECT_GT(dr_rmse, 2.0);
  EXPECT_LT(linear_rmse, 0.2 * dr_rmse);
  EXPECT_EQ(linear.pose(0).north, world.dead_reckoning[0].north);  // the fixed node stays
  const PoseGraphSummary summary = linear.Solve();
  EXPECT_EQ(summary.num_rejected, 0);
  EXPECT_LE(PositionRmse(linear.poses(), world.truth),
            PositionRmse(from_dr.poses(), world.truth) + 0.01);
  EXPECT_LT(PositionRmse(linear.poses(), world.truth), 0.5);
}

TEST(PoseGraphTest, FusedLoopWithMultiplicityActsLikeItsMembers) {
  // n copies of each loop, or one loop with n times the information and multiplicity n: the
  // same solution, weights and rejections under the robust default (including a false loop).
  const SquareWorld world(3, 11);
  const int n = 6;
  PoseGraph copies = world.Build(PoseGraphOptions(), false);
  PoseGraph fused = world.Build(PoseGraphOptions(), false);
  std::vector<common::RelativePoseConstraint> loops = world.loops;
  loops.push_back(FalseClosure(world));
  int fused_false = -1;
  for (const auto& c : loops) {
    for (int k = 0; k < n; ++k) copies.AddConstraint(c);
    common::RelativePoseConstraint f = c;
    f.information *= n;
    fused_false = fused.AddConstraint(f, false, n);
  }
  const PoseGraphSummary a = copies.Solve();
  const PoseGraphSummary b = fused.Solve();
  EXPECT_EQ(a.num_rejected, n);  // the n copies of the false loop
  EXPECT_EQ(b.num_rejected, 1);
  EXPECT_TRUE(fused.results()[fused_false].rejected);
  EXPECT_LT(CompareTrajectories(copies.poses(), fused.poses()).position_rmse, 1e-6);
  const int first_loop = static_cast<int>(world.odometry.size());
  for (size_t i = 0; i < world.loops.size(); ++i) {
    const ConstraintResult& ra = copies.results()[first_loop + n * i];
    const ConstraintResult& rb = fused.results()[first_loop + i];
    EXPECT_NEAR(rb.chi2, n * ra.chi2, 1e-6 * (1 + rb.chi2));
    EXPECT_NEAR(rb.weight, ra.weight, 1e-9);
  }
}

TEST(PoseGraphTest, MarginalCovariances) {
  const SquareWorld world(2, 9);
  PoseGraphOptions options;
  options.compute_covariance = true;
  PoseGraph odometry_only = world.Build(options, false);
  ASSERT_TRUE(odometry_only.Solve().covariance_ok);
  const auto& cov = odometry_only.covariances();
  ASSERT_EQ(cov.size(), world.truth.size());
  EXPECT_NEAR(cov[0].norm(), 0.0, 1e-15);  // the fixed node
  // Along an odometry chain the heading variance adds up: node i has i * sigma_theta^2.
  for (size_t i = 1; i < cov.size(); ++i) {
    EXPECT_NEAR(cov[i](2, 2), i * 0.02 * 0.02, 1e-9) << i;
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov[i]).eigenvalues().minCoeff(), 0.0);
  }
  EXPECT_GT(cov.back().trace(), 10 * cov[5].trace());
  PoseGraph closed = world.Build(options, true);
  ASSERT_TRUE(closed.Solve().covariance_ok);
  EXPECT_LT(closed.covariances().back().trace(), 0.5 * cov.back().trace());
}

TEST(PoseGraphTest, BadConstraintsAreDataErrors) {
  PoseGraph graph{PoseGraphOptions()};
  graph.AddNode({});
  graph.AddNode({1.0, 0.0, 0.0});
  common::RelativePoseConstraint c;
  c.from = 0;
  c.to = 2;
  EXPECT_THROW(graph.AddConstraint(c), common::DataError);
  c.to = 0;
  EXPECT_THROW(graph.AddConstraint(c), common::DataError);
  c.to = 1;
  c.information(1, 1) = -1.0;
  EXPECT_THROW(graph.AddConstraint(c), common::DataError);
  c.information = Eigen::Matrix3d::Identity();
  c.measurement.north = std::nan("");
  EXPECT_THROW(graph.AddConstraint(c), common::DataError);
}

TEST(PoseGraphOptionsTest, DefaultsValidateAndBadValuesNameTheKey) {
  EXPECT_NO_THROW(PoseGraphOptions().Validate());
  const auto expect_key = [](PoseGraphOptions o, const std::string& key) {
    try {
      o.Validate();
      ADD_FAILURE() << "no error for " << key;
    } catch (const common::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  PoseGraphOptions o;
  o.loop_loss_scale = 0.0;
  expect_key(o, "backend.robust.scale");
  o = PoseGraphOptions();
  o.rejection_chi2 = -1.0;
  expect_key(o, "backend.robust.rejection_chi2");
  o = PoseGraphOptions();
  o.gnc_quantile = 1.5;
  expect_key(o, "backend.robust.gnc_quantile");
  o = PoseGraphOptions();
  o.gnc_factor = 1.0;
  expect_key(o, "backend.robust.gnc_factor");
  o = PoseGraphOptions();
  o.max_iterations = 0;
  expect_key(o, "backend.solver.max_iterations");
  o = PoseGraphOptions();
  o.num_threads = 0;
  expect_key(o, "backend.solver.num_threads");
  o = PoseGraphOptions();
  o.intermediate_function_tolerance = 0.0;
  expect_key(o, "backend.solver.intermediate_function_tolerance");
}

TEST(TrajectoryMetricsTest, AlignmentUndoesARigidMotion) {
  common::Rng rng(10);
  std::vector<Pose2> truth, moved;
  const Pose2 t{5.0, -3.0, 0.7};
  for (int i = 0; i < 50; ++i) {
    truth.push_back({10 * rng.Uniform(), 10 * rng.Uniform(), rng.Uniform()});
    moved.push_back(common::Compose(common::Inverse(t), truth.back()));
  }
  const Pose2 a = AlignSE2(moved, truth);
  EXPECT_NEAR(a.north, t.north, 1e-9);
  EXPECT_NEAR(a.east, t.east, 1e-9);
  EXPECT_NEAR(a.heading, t.heading, 1e-12);
  EXPECT_NEAR(CompareTrajectories(moved, truth, a).position_rmse, 0.0, 1e-9);
  EXPECT_NEAR(CompareTrajectories(moved, truth, a).heading_rmse, 0.0, 1e-9);
  EXPECT_GT(CompareTrajectories(moved, truth).position_rmse, 1.0);
}

}  // namespace
}  // namespace wheelslam::backend
