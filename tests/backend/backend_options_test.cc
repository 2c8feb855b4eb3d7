// backend.* config keys: the defaults validate, the fragment documented in backend/README.md
// loads with every key used, degrees are converted, and each bad value names its key.
#include "pipeline/pipeline_options.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"

namespace wheelslam::pipeline {
namespace {

TEST(BackendOptionsTest, DefaultsValidate) {
  EXPECT_NO_THROW(backend::BackendOptions().Validate());
  common::Config empty;
  const backend::BackendOptions o = ReadBackendOptions(empty);
  EXPECT_TRUE(o.enabled);
  EXPECT_EQ(o.graph.loop_loss, backend::LossKind::kDcs);
}

/// The ```yaml block of backend/README.md that follows the line "<!-- config fragment -->".
std::string ReadmeFragment() {
  std::ifstream in(std::string(WHEELSLAM_SOURCE_DIR) + "/backend/README.md");
  std::string line, yaml;
  bool marker = false, inside = false;
  while (std::getline(in, line)) {
    if (line.find("<!-- config fragment -->") != std::string::npos) marker = true;
    if (marker && !inside && line.rfind("```yaml", 0) == 0) {
      inside = true;
      continue;
    }
    if (inside && line.rfind("```", 0) == 0) break;
    if (inside) yaml += line + "\n";
  }
  return yaml;
}

TEST(BackendOptionsTest, ReadmeFragmentLoadsWithEveryKeyUsedAndEqualsTheDefaults) {
  const std::string yaml = ReadmeFragment();
  ASSERT_FALSE(yaml.empty()) << "no config fragment in backend/README.md";
  common::Config config = common::Config::FromString(yaml, "README fragment");
  const backend::BackendOptions o = ReadBackendOptions(config);
  EXPECT_NO_THROW(config.CheckAllKeysUsed());
  const backend::BackendOptions d;
  EXPECT_EQ(o.keyframe_spacing_rows, d.keyframe_spacing_rows);
  EXPECT_DOUBLE_EQ(o.constraint.cross_track_std_m, d.constraint.cross_track_std_m);
  EXPECT_NEAR(o.constraint.heading_std_rad, d.constraint.heading_std_rad, 1e-12);
  EXPECT_NEAR(o.min_heading_increment_std_rad, d.min_heading_increment_std_rad, 1e-12);
  EXPECT_EQ(o.constraint.pairs, d.constraint.pairs);
  EXPECT_EQ(o.constraint.max_lag_rows, d.constraint.max_lag_rows);
  EXPECT_EQ(o.graph.loop_loss, d.graph.loop_loss);
  EXPECT_DOUBLE_EQ(o.graph.loop_loss_scale, d.graph.loop_loss_scale);
  EXPECT_EQ(o.graph.reject_outliers, d.graph.reject_outliers);
  EXPECT_EQ(o.incremental_max_iterations, d.incremental_max_iterations);
  EXPECT_EQ(o.incremental_window_nodes, d.incremental_window_nodes);
  EXPECT_EQ(o.incremental_full_solve_nodes, d.incremental_full_solve_nodes);
  EXPECT_EQ(o.incremental_revisit_refresh_rows, d.incremental_revisit_refresh_rows);
  EXPECT_EQ(o.final_fresh_start, d.final_fresh_start);
  EXPECT_DOUBLE_EQ(o.incremental_full_solve_growth, d.incremental_full_solve_growth);
  EXPECT_EQ(o.graph.max_iterations, d.graph.max_iterations);
  EXPECT_EQ(o.revisit_model, d.revisit_model);
  EXPECT_EQ(o.distance_std_ratio, d.distance_std_ratio);
  EXPECT_EQ(o.heading_increment_std_rad, d.heading_increment_std_rad);
  EXPECT_EQ(o.revisit.max_lag_rows, d.revisit.max_lag_rows);
  EXPECT_EQ(o.revisit.min_lag_rows, d.revisit.min_lag_rows);
  EXPECT_DOUBLE_EQ(o.revisit.lag_fraction, d.revisit.lag_fraction);
  EXPECT_EQ(o.revisit.sample_spacing_rows, d.revisit.sample_spacing_rows);
  EXPECT_DOUBLE_EQ(o.revisit.lag_std_scale, d.revisit.lag_std_scale);
  EXPECT_DOUBLE_EQ(o.revisit.cross_track_std_m, d.revisit.cross_track_std_m);
  EXPECT_NEAR(o.revisit.heading_std_rad, d.revisit.heading_std_rad, 1e-12);
  EXPECT_NEAR(o.revisit.curvature_clamp_rad, d.revisit.curvature_clamp_rad, 1e-12);
  EXPECT_NEAR(o.revisit.max_curvature_rms_rad, d.revisit.max_curvature_rms_rad, 1e-12);
  EXPECT_DOUBLE_EQ(o.revisit.fallback_along_std_m, d.revisit.fallback_along_std_m);
  EXPECT_DOUBLE_EQ(o.revisit.fallback_along_fraction, d.revisit.fallback_along_fraction);
  EXPECT_DOUBLE_EQ(o.revisit.along_drift_fraction, d.revisit.along_drift_fraction);
  EXPECT_EQ(o.revisit.verify_lanes, d.revisit.verify_lanes);
}

TEST(BackendOptionsTest, ConstraintModelAndOdometryOverrides) {
  common::Config config = common::Config::FromString(
      "backend: {constraint: {model: closure}, odometry: {distance_std_ratio: 0.01, "
      "heading_increment_std_deg: 0.1}}",
      "test");
  const backend::BackendOptions o = ReadBackendOptions(config);
  EXPECT_FALSE(o.revisit_model);
  EXPECT_DOUBLE_EQ(o.distance_std_ratio, 0.01);
  EXPECT_NEAR(o.heading_increment_std_rad, common::DegToRad(0.1), 1e-15);
  common::Config unchecked =
      common::Config::FromString("backend: {revisit: {verify_lanes: false}}", "test");
  EXPECT_FALSE(ReadBackendOptions(unchecked).revisit.verify_lanes);
  for (const char* bad : {"backend: {revisit: {verify_lanes: 2}}","backend: {constraint: {model: pairs}}",
                          "backend: {odometry: {distance_std_ratio: -1}}",
                          "backend: {odometry: {heading_increment_std_deg: fast}}",
                          "backend: {revisit: {max_lag_rows: 0}}",
                          "backend: {revisit: {lag_fraction: 2}}",
                          "backend: {revisit: {fallback_along_fraction: -0.01}}",
                          "backend: {revisit: {along_drift_fraction: 0.5}}",
                          "backend: {revisit: {cross_track_std_m: 0}}",
                          "backend: {revisit: {min_roll_correlation: 1.5}}"}) {
    common::Config c = common::Config::FromString(bad, "test");
    EXPECT_THROW(ReadBackendOptions(c).Validate(), common::ConfigError) << bad;
  }
}

TEST(BackendOptionsTest, DegreesAndOverrides) {
  common::Config config = common::Config::FromString(
      "backend:\n  constraint:\n    heading_std_deg: 4.0\n", "test.yaml");
  config.Override("backend.robust.loss=cauchy");
  config.Override("backend.enabled=false");
  const backend::BackendOptions o = ReadBackendOptions(config);
  EXPECT_NEAR(o.constraint.heading_std_rad, common::DegToRad(4.0), 1e-15);
  EXPECT_EQ(o.graph.loop_loss, backend::LossKind::kCauchy);
  EXPECT_FALSE(o.enabled);
  EXPECT_NO_THROW(config.CheckAllKeysUsed());
}

TEST(BackendOptionsTest, BadValuesNameTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"backend.robust.loss=tukey", "backend.robust.loss"},
      {"backend.robust.scale=0", "backend.robust.scale"},
      {"backend.robust.gnc_quantile=0", "backend.robust.gnc_quantile"},
      {"backend.keyframe_spacing_rows=0", "backend.keyframe_spacing_rows"},
      {"backend.odometry.min_distance_std_m=0", "backend.odometry.min_distance_std_m"},
      {"backend.odometry.min_heading_increment_std_deg=-1",
       "backend.odometry.min_heading_increment_std_deg"},
      {"backend.odometry.heading_scale_std_ratio=-0.1", "backend.odometry.heading_scale_std_ratio"},
      {"backend.odometry.heading_bias_std_deg_per_100m=-0.3",
       "backend.odometry.heading_bias_std_deg_per_100m"},
      {"backend.odometry.heading_bias_correlation_m=0", "backend.odometry.heading_bias_correlation_m"},
      {"backend.odometry.heading_drift_std_deg_per_100m=nan",
       "backend.odometry.heading_drift_std_deg_per_100m"},
      {"backend.odometry.distance_scale_std=0.9", "backend.odometry.distance_scale_std"},
      {"backend.odometry.estimate_distance_scale=2", "backend.odometry.estimate_distance_scale"},
      {"backend.constraint.pairs=0", "backend.constraint.pairs"},
      {"backend.constraint.pair_spacing_rows=200", "backend.constraint.pair_spacing_rows"},
      {"backend.constraint.cross_track_std_m=-1", "backend.constraint.cross_track_std_m"},
      {"backend.constraint.heading_std_deg=0", "backend.constraint.heading_std_deg"},
      {"backend.constraint.max_lag_rows=-2", "backend.constraint.max_lag_rows"},
      {"backend.solver.max_iterations=0", "backend.solver.max_iterations"},
      {"backend.solver.incremental_max_iterations=0", "backend.solver.incremental_max_iterations"},
      {"backend.incremental.window_nodes=-1", "backend.incremental.window_nodes"},
      {"backend.incremental.full_solve_nodes=0", "backend.incremental.full_solve_nodes"},
      {"backend.incremental.full_solve_growth=0", "backend.incremental.full_solve_growth"},
      {"backend.incremental.revisit_refresh_rows=-1", "backend.incremental.revisit_refresh_rows"},
      {"backend.enabled=maybe", "backend.enabled"},
      {"backend.keyframe_spacing_rows=ten", "backend.keyframe_spacing_rows"},
  };
  for (const auto& [assignment, key] : cases) {
    common::Config config("test.yaml");
    config.Override(assignment);
    try {
      ReadBackendOptions(config);
      ADD_FAILURE() << "no error for " << assignment;
    } catch (const common::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(key), std::string::npos) << what;
      EXPECT_NE(what.find("test.yaml"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace wheelslam::pipeline
