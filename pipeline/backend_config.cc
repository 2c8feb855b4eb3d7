// backend.* of the config to backend::BackendOptions.
#include <optional>
#include <stdexcept>
#include <string>

#include "common/angles.h"
#include "common/error.h"
#include "pipeline/pipeline_options.h"

namespace wheelslam::pipeline {

namespace {

// A key that is `frontend` (take the front-end's value: returns -1) or a number >= 0.
double FrontendOrNumber(common::Config& config, const std::string& key, double scale) {
  const std::optional<std::string> text = config.GetScalar(key);
  if (!text || *text == "frontend") {
    config.RecordEffective(key, YAML::Node("frontend"));
    return -1.0;
  }
  double value = 0.0;
  try {
    size_t used = 0;
    value = std::stod(*text, &used);
    if (used != text->size()) throw std::invalid_argument(*text);
  } catch (const std::exception&) {
    config.Fail(key, "expected 'frontend' or a number >= 0, got '" + *text + "'");
  }
  if (!(value >= 0.0 && value <= 1e3)) {
    config.Fail(key, "expected 'frontend' or a number in [0, 1000], got '" + *text + "'");
  }
  config.RecordEffective(key, YAML::Node(value));
  return value * scale;
}

}  // namespace

backend::BackendOptions ReadBackendOptions(common::Config& config) {
  backend::BackendOptions o;
  o.enabled = config.GetBool("backend.enabled", o.enabled);
  o.keyframe_spacing_rows = config.GetInt("backend.keyframe_spacing_rows", o.keyframe_spacing_rows);
  o.final_keyframe_spacing_rows =
      config.GetInt("backend.final_keyframe_spacing_rows", o.final_keyframe_spacing_rows);
  o.solve_every_update = config.GetBool("backend.solve_every_update", o.solve_every_update);
  o.fuse_loops = config.GetBool("backend.fuse_loops", o.fuse_loops);
  o.linear_initialization =
      config.GetBool("backend.linear_initialization", o.linear_initialization);
  o.check_final_batch = config.GetBool("backend.check_final_batch", o.check_final_batch);
  o.compute_covariance = config.GetBool("backend.compute_covariance", o.compute_covariance);

  o.min_distance_std_m =
      config.GetDouble("backend.odometry.min_distance_std_m", o.min_distance_std_m);
  o.min_heading_increment_std_rad =
      common::DegToRad(config.GetDouble("backend.odometry.min_heading_increment_std_deg",
                                        common::RadToDeg(o.min_heading_increment_std_rad)));
  o.lateral_std_m = config.GetDouble("backend.odometry.lateral_std_m", o.lateral_std_m);
  o.heading_scale_std_ratio =
      config.GetDouble("backend.odometry.heading_scale_std_ratio", o.heading_scale_std_ratio);
  o.heading_bias_std_rad_per_m =
      common::DegToRad(config.GetDouble("backend.odometry.heading_bias_std_deg_per_100m",
                                        common::RadToDeg(o.heading_bias_std_rad_per_m) * 100.0)) /
      100.0;
  o.heading_bias_correlation_m = config.GetDouble("backend.odometry.heading_bias_correlation_m",
                                                  o.heading_bias_correlation_m);
  o.heading_bias_segment_rows = config.GetInt("backend.odometry.heading_bias_segment_rows",
                                              o.heading_bias_segment_rows);
  o.heading_drift_std_rad_per_m =
      common::DegToRad(config.GetDouble("backend.odometry.heading_drift_std_deg_per_100m",
                                        common::RadToDeg(o.heading_drift_std_rad_per_m) * 100.0)) /
      100.0;
  o.distance_scale_std =
      config.GetDouble("backend.odometry.distance_scale_std", o.distance_scale_std);
  o.estimate_distance_scale =
      config.GetBool("backend.odometry.estimate_distance_scale", o.estimate_distance_scale);
  o.distance_std_ratio = FrontendOrNumber(config, "backend.odometry.distance_std_ratio", 1.0);
  o.heading_increment_std_rad =
      FrontendOrNumber(config, "backend.odometry.heading_increment_std_deg", common::DegToRad(1.0));

  const std::string model = config.GetString("backend.constraint.model", "revisit");
  if (model != "revisit" && model != "closure") {
    config.Fail("backend.constraint.model", "got '" + model + "', expected revisit or closure");
  }
  o.revisit_model = model == "revisit";
  backend::RevisitModelOptions& r = o.revisit;
  r.max_gap_rows = config.GetInt("backend.revisit.max_gap_rows", r.max_gap_rows);
  r.max_offset_jump_rows =
      config.GetInt("backend.revisit.max_offset_jump_rows", r.max_offset_jump_rows);
  r.lag_fraction = config.GetDouble("backend.revisit.lag_fraction", r.lag_fraction);
  r.min_lag_rows = config.GetInt("backend.revisit.min_lag_rows", r.min_lag_rows);
  r.max_lag_rows = config.GetInt("backend.revisit.max_lag_rows", r.max_lag_rows);
  r.profile_margin_rows =
      config.GetInt("backend.revisit.profile_margin_rows", r.profile_margin_rows);
  r.sample_spacing_rows =
      config.GetInt("backend.revisit.sample_spacing_rows", r.sample_spacing_rows);
  r.curvature_smoothing_rows =
      config.GetInt("backend.revisit.curvature_smoothing_rows", r.curvature_smoothing_rows);
  r.curvature_clamp_rad = common::DegToRad(config.GetDouble(
      "backend.revisit.curvature_clamp_deg", common::RadToDeg(r.curvature_clamp_rad)));
  r.lag_std_scale = config.GetDouble("backend.revisit.lag_std_scale", r.lag_std_scale);
  r.fallback_along_std_m =
      config.GetDouble("backend.revisit.fallback_along_std_m", r.fallback_along_std_m);
  r.fallback_along_fraction =
      config.GetDouble("backend.revisit.fallback_along_fraction", r.fallback_along_fraction);
  r.min_along_std_m = config.GetDouble("backend.revisit.min_along_std_m", r.min_along_std_m);
  r.along_drift_fraction =
      config.GetDouble("backend.revisit.along_drift_fraction", r.along_drift_fraction);
  r.cross_track_std_m = config.GetDouble("backend.revisit.cross_track_std_m", r.cross_track_std_m);
  r.heading_std_rad = common::DegToRad(config.GetDouble(
      "backend.revisit.heading_std_deg", common::RadToDeg(r.heading_std_rad)));
  r.lane_width_m = config.GetDouble("backend.revisit.lane_width_m", r.lane_width_m);
  r.lane_change_probability =
      config.GetDouble("backend.revisit.lane_change_probability", r.lane_change_probability);
  r.verify_lanes = config.GetBool("backend.revisit.verify_lanes", r.verify_lanes);
  r.heading_window_rows =
      config.GetInt("backend.revisit.heading_window_rows", r.heading_window_rows);
  r.min_roll_correlation =
      config.GetDouble("backend.revisit.min_roll_correlation", r.min_roll_correlation);
  r.max_curvature_rms_rad = common::DegToRad(config.GetDouble(
      "backend.revisit.max_curvature_rms_deg", common::RadToDeg(r.max_curvature_rms_rad)));

  backend::ConstraintModelOptions& c = o.constraint;
  c.sequence_length = config.GetInt("backend.constraint.sequence_length", c.sequence_length);
  c.max_lag_rows = config.GetInt("backend.constraint.max_lag_rows", c.max_lag_rows);
  c.subsample = config.GetBool("backend.constraint.subsample", c.subsample);
  c.pairs = config.GetInt("backend.constraint.pairs", c.pairs);
  c.pair_spacing_rows = config.GetInt("backend.constraint.pair_spacing_rows", c.pair_spacing_rows);
  c.along_track_std_m =
      config.GetDouble("backend.constraint.along_track_std_m", c.along_track_std_m);
  c.cross_track_std_m =
      config.GetDouble("backend.constraint.cross_track_std_m", c.cross_track_std_m);
  c.heading_std_rad = common::DegToRad(
      config.GetDouble("backend.constraint.heading_std_deg", common::RadToDeg(c.heading_std_rad)));
  c.split_information = config.GetBool("backend.constraint.split_information", c.split_information);

  backend::PoseGraphOptions& g = o.graph;
  const std::string loss =
      config.GetString("backend.robust.loss", backend::LossKindName(g.loop_loss));
  if (!backend::ParseLossKind(loss, &g.loop_loss)) {
    config.Fail("backend.robust.loss", "expected none, huber, cauchy or dcs, got '" + loss + "'");
  }
  g.loop_loss_scale = config.GetDouble("backend.robust.scale", g.loop_loss_scale);
  g.graduated = config.GetBool("backend.robust.graduated", g.graduated);
  g.gnc_quantile = config.GetDouble("backend.robust.gnc_quantile", g.gnc_quantile);
  g.gnc_factor = config.GetDouble("backend.robust.gnc_factor", g.gnc_factor);
  g.gnc_stage_iterations =
      config.GetInt("backend.robust.gnc_stage_iterations", g.gnc_stage_iterations);
  g.reject_outliers = config.GetBool("backend.robust.reject_outliers", g.reject_outliers);
  g.rejection_chi2 = config.GetDouble("backend.robust.rejection_chi2", g.rejection_chi2);
  g.max_rejection_rounds =
      config.GetInt("backend.robust.max_rejection_rounds", g.max_rejection_rounds);
  g.max_iterations = config.GetInt("backend.solver.max_iterations", g.max_iterations);
  o.incremental_max_iterations =
      config.GetInt("backend.solver.incremental_max_iterations", o.incremental_max_iterations);
  o.incremental_function_tolerance = config.GetDouble(
      "backend.solver.incremental_function_tolerance", o.incremental_function_tolerance);
  o.incremental_window_nodes =
      config.GetInt("backend.incremental.window_nodes", o.incremental_window_nodes);
  o.incremental_full_solve_nodes =
      config.GetInt("backend.incremental.full_solve_nodes", o.incremental_full_solve_nodes);
  o.incremental_full_solve_growth = config.GetDouble("backend.incremental.full_solve_growth",
                                                      o.incremental_full_solve_growth);
  o.final_fresh_start =
      config.GetBool("backend.incremental.final_fresh_start", o.final_fresh_start);
  o.incremental_revisit_refresh_rows = config.GetInt("backend.incremental.revisit_refresh_rows",
                                                     o.incremental_revisit_refresh_rows);
  g.intermediate_function_tolerance = config.GetDouble(
      "backend.solver.intermediate_function_tolerance", g.intermediate_function_tolerance);
  g.function_tolerance =
      config.GetDouble("backend.solver.function_tolerance", g.function_tolerance);
  g.gradient_tolerance =
      config.GetDouble("backend.solver.gradient_tolerance", g.gradient_tolerance);
  g.parameter_tolerance =
      config.GetDouble("backend.solver.parameter_tolerance", g.parameter_tolerance);
  g.num_threads = config.GetInt("backend.solver.num_threads", g.num_threads);

  try {
    o.Validate();
  } catch (const common::ConfigError& e) {
    throw common::ConfigError(config.source() + ": " + e.what());
  }
  return o;
}

}  // namespace wheelslam::pipeline
