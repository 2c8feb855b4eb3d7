// backend.* config keys: the defaults validate, the table, config/default.yaml and
// BackendOptions::Validate agree, degrees are converted, and each bad value names its key.
#include "pipeline/pipeline_options.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/angles.h"
#include "common/error.h"
#include "tests/common/option_table_probe.h"

namespace wheelslam::pipeline {
namespace {

TEST(BackendOptionsTest, DefaultsValidate) {
  EXPECT_NO_THROW(backend::BackendOptions().Validate());
  common::Config empty;
  const backend::BackendOptions o = ReadBackendOptions(empty);
  EXPECT_TRUE(o.enabled);
  EXPECT_EQ(o.graph.loop_loss, backend::LossKind::kDcs);
}

// config/default.yaml lists every backend key with the table's default (the options struct's),
// and nothing else under backend:.
TEST(BackendKeysTest, DefaultYamlListsEveryKeyWithItsDefault) {
  common::Config file =
      common::Config::FromFile(std::string(WHEELSLAM_SOURCE_DIR) + "/config/default.yaml");
  common::Config empty;
  const backend::BackendOptions from_file = ReadBackendOptions(file);
  ReadBackendOptions(empty);
  for (const common::OptionRow<backend::BackendOptions>& row : BackendKeys().rows()) {
    EXPECT_TRUE(file.Has(row.path)) << row.path << " missing from config/default.yaml";
    EXPECT_EQ(testing::EffectiveAt(file, row.path), testing::EffectiveAt(empty, row.path))
        << row.path;
  }
  EXPECT_EQ(BackendKeys().rows().size(), 23u);
  const backend::BackendOptions d;
  EXPECT_EQ(from_file.heading_drift_std_rad_per_m, d.heading_drift_std_rad_per_m);
  EXPECT_EQ(from_file.revisit.heading_std_rad, d.revisit.heading_std_rad);
  EXPECT_EQ(from_file.graph.loop_loss, d.graph.loop_loss);
  EXPECT_EQ(from_file.distance_std_ratio, d.distance_std_ratio);
}

TEST(BackendKeysTest, ValidateAgreesWithTheTable) {
  testing::ExpectValidateRejectsOutsideEveryRange<backend::BackendOptions>(
      BackendKeys(), backend::BackendOptions(),
      [](const backend::BackendOptions& o) { o.Validate(); }, "backend.");
}

TEST(BackendKeysTest, MessagesNameTheFileTheKeyAndTheRule) {
  const auto message = [](const std::string& yaml) {
    common::Config config = common::Config::FromString(yaml, "bad.yaml");
    return testing::ConfigErrorOf([&] { ReadBackendOptions(config); });
  };
  EXPECT_EQ(message("backend: {keyframe_spacing_rows: 0}\n"),
            "bad.yaml: key backend.keyframe_spacing_rows: 0 must be in [1, 2^30]");
  EXPECT_EQ(message("backend: {revisit: {lane_width_m: 1e200}}\n"),
            "bad.yaml: key backend.revisit.lane_width_m: 1e+200 must be in [0, 100] (0: off)");
  EXPECT_EQ(message("backend: {odometry: {heading_drift_std_deg_per_100m: -1}}\n"),
            "bad.yaml: key backend.odometry.heading_drift_std_deg_per_100m: -1 must be in "
            "[0, 1000]");
  EXPECT_EQ(message("backend: {robust: {loss: tukey}}\n"),
            "bad.yaml: key backend.robust.loss: expected none, huber, cauchy or dcs, got 'tukey'");
  EXPECT_EQ(message("backend: {odometry: {distance_std_ratio: fast}}\n"),
            "bad.yaml: key backend.odometry.distance_std_ratio: expected 'frontend' or a number "
            ">= 0, got 'fast'");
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
