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
  EXPECT_EQ(o.graph.loop_loss, d.graph.loop_loss);
  EXPECT_DOUBLE_EQ(o.graph.loop_loss_scale, d.graph.loop_loss_scale);
  EXPECT_EQ(o.graph.reject_outliers, d.graph.reject_outliers);
  EXPECT_EQ(o.incremental_window_nodes, d.incremental_window_nodes);
  EXPECT_EQ(o.graph.max_iterations, d.graph.max_iterations);
  EXPECT_EQ(o.distance_std_ratio, d.distance_std_ratio);
  EXPECT_EQ(o.heading_increment_std_rad, d.heading_increment_std_rad);
  EXPECT_DOUBLE_EQ(o.revisit.cross_track_std_m, d.revisit.cross_track_std_m);
  EXPECT_NEAR(o.revisit.heading_std_rad, d.revisit.heading_std_rad, 1e-12);
}

TEST(BackendOptionsTest, OdometryOverrides) {
  common::Config config = common::Config::FromString(
      "backend: {odometry: {distance_std_ratio: 0.01, heading_increment_std_deg: 0.1}}", "test");
  const backend::BackendOptions o = ReadBackendOptions(config);
  EXPECT_DOUBLE_EQ(o.distance_std_ratio, 0.01);
  EXPECT_NEAR(o.heading_increment_std_rad, common::DegToRad(0.1), 1e-15);
  for (const char* bad : {"backend: {odometry: {distance_std_ratio: -1}}",
                          "backend: {odometry: {heading_increment_std_deg: fast}}",
                          "backend: {revisit: {lane_change_probability: 1}}",
                          "backend: {revisit: {cross_track_std_m: 0}}",
                          "backend: {revisit: {min_roll_correlation: 1.5}}"}) {
    common::Config c = common::Config::FromString(bad, "test");
    EXPECT_THROW(ReadBackendOptions(c).Validate(), common::ConfigError) << bad;
  }
}

TEST(BackendOptionsTest, DegreesAndOverrides) {
  common::Config config = common::Config::FromString(
      "backend:\n  revisit:\n    heading_std_deg: 4.0\n", "test.yaml");
  config.Override("backend.robust.loss=cauchy");
  config.Override("backend.enabled=false");
  const backend::BackendOptions o = ReadBackendOptions(config);
  EXPECT_NEAR(o.revisit.heading_std_rad, common::DegToRad(4.0), 1e-15);
  EXPECT_EQ(o.graph.loop_loss, backend::LossKind::kCauchy);
  EXPECT_FALSE(o.enabled);
  EXPECT_NO_THROW(config.CheckAllKeysUsed());
}

TEST(BackendOptionsTest, BadValuesNameTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"backend.robust.loss=tukey", "backend.robust.loss"},
      {"backend.robust.scale=0", "backend.robust.scale"},
      {"backend.robust.rejection_chi2=0", "backend.robust.rejection_chi2"},
      {"backend.keyframe_spacing_rows=0", "backend.keyframe_spacing_rows"},
      {"backend.revisit.heading_std_deg=-1", "backend.revisit.heading_std_deg"},
      {"backend.odometry.heading_drift_std_deg_per_100m=nan",
       "backend.odometry.heading_drift_std_deg_per_100m"},
      {"backend.odometry.distance_scale_std=0.9", "backend.odometry.distance_scale_std"},
      {"backend.solver.max_iterations=0", "backend.solver.max_iterations"},
      {"backend.incremental.window_nodes=-1", "backend.incremental.window_nodes"},
      {"backend.solver.num_threads=0", "backend.solver.num_threads"},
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
