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
  o.check_final_batch = config.GetBool("backend.check_final_batch", o.check_final_batch);
  o.compute_covariance = config.GetBool("backend.compute_covariance", o.compute_covariance);

  o.heading_drift_std_rad_per_m =
      common::DegToRad(config.GetDouble("backend.odometry.heading_drift_std_deg_per_100m",
                                        common::RadToDeg(o.heading_drift_std_rad_per_m) * 100.0)) /
      100.0;
  o.distance_scale_std =
      config.GetDouble("backend.odometry.distance_scale_std", o.distance_scale_std);
  o.distance_std_ratio = FrontendOrNumber(config, "backend.odometry.distance_std_ratio", 1.0);
  o.heading_increment_std_rad =
      FrontendOrNumber(config, "backend.odometry.heading_increment_std_deg", common::DegToRad(1.0));

  backend::RevisitModelOptions& r = o.revisit;
  r.cross_track_std_m = config.GetDouble("backend.revisit.cross_track_std_m", r.cross_track_std_m);
  r.heading_std_rad = common::DegToRad(config.GetDouble(
      "backend.revisit.heading_std_deg", common::RadToDeg(r.heading_std_rad)));
  r.lane_width_m = config.GetDouble("backend.revisit.lane_width_m", r.lane_width_m);
  r.lane_change_probability =
      config.GetDouble("backend.revisit.lane_change_probability", r.lane_change_probability);
  r.min_roll_correlation =
      config.GetDouble("backend.revisit.min_roll_correlation", r.min_roll_correlation);

  backend::PoseGraphOptions& g = o.graph;
  const std::string loss =
      config.GetString("backend.robust.loss", backend::LossKindName(g.loop_loss));
  if (!backend::ParseLossKind(loss, &g.loop_loss)) {
    config.Fail("backend.robust.loss", "expected none, huber, cauchy or dcs, got '" + loss + "'");
  }
  g.loop_loss_scale = config.GetDouble("backend.robust.scale", g.loop_loss_scale);
  g.reject_outliers = config.GetBool("backend.robust.reject_outliers", g.reject_outliers);
  g.rejection_chi2 = config.GetDouble("backend.robust.rejection_chi2", g.rejection_chi2);
  g.max_iterations = config.GetInt("backend.solver.max_iterations", g.max_iterations);
  o.incremental_window_nodes =
      config.GetInt("backend.incremental.window_nodes", o.incremental_window_nodes);
  g.num_threads = config.GetInt("backend.solver.num_threads", g.num_threads);

  try {
    o.Validate();
  } catch (const common::ConfigError& e) {
    throw common::ConfigError(config.source() + ": " + e.what());
  }
  return o;
}

}  // namespace wheelslam::pipeline
