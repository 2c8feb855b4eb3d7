#include "apps/ins_options.h"

#include <cmath>
#include <limits>

#include "common/angles.h"
#include "common/error.h"
#include "common/trajectory_io.h"

namespace wheelslam::apps {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d GetVector3(common::Config* c, const std::string& key,
                           const Eigen::Vector3d& fallback) {
  const std::optional<YAML::Node> list = c->GetList(key);
  if (!list) {
    YAML::Node effective(YAML::NodeType::Sequence);
    for (int i = 0; i < 3; ++i) effective.push_back(fallback[i]);
    c->RecordEffective(key, effective);
    return fallback;
  }
  if (list->size() != 3) c->Fail(key, "expected 3 numbers, e.g. [0.0, 0.0, 0.02]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    try {
      v[i] = (*list)[i].as<double>();
    } catch (const YAML::Exception&) {
      c->Fail(key, "element " + std::to_string(i) + " is not a number");
    }
    if (!std::isfinite(v[i])) c->Fail(key, "element " + std::to_string(i) + " is not finite");
  }
  return v;
}

void GetNames3(common::Config* c, const std::string& key, std::string names[3]) {
  const std::optional<YAML::Node> list = c->GetList(key);
  if (!list) {
    YAML::Node effective(YAML::NodeType::Sequence);
    for (int i = 0; i < 3; ++i) effective.push_back(names[i]);
    c->RecordEffective(key, effective);
    return;
  }
  if (list->size() != 3) c->Fail(key, "expected 3 column names, e.g. [Gyr_X, Gyr_Y, Gyr_Z]");
  for (int i = 0; i < 3; ++i) names[i] = (*list)[i].as<std::string>();
}

// A number, or a word meaning "none" (returned as NaN).
double GetNumberOr(common::Config* c, const std::string& key, const std::string& word,
                   double fallback) {
  const std::optional<std::string> text = c->GetScalar(key);
  if (!text) {
    c->RecordEffective(key, std::isnan(fallback) ? YAML::Node(word) : YAML::Node(fallback));
    return fallback;
  }
  if (*text == word) {
    c->RecordEffective(key, YAML::Node(word));
    return kNaN;
  }
  size_t used = 0;
  double v = kNaN;
  try {
    v = std::stod(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text->size() || !std::isfinite(v)) {
    c->Fail(key, "expected a number or '" + word + "', got '" + *text + "'");
  }
  c->RecordEffective(key, YAML::Node(v));
  return v;
}

}  // namespace

Eigen::Vector3d ParseAxis(const common::Config& config, const std::string& key,
                          const std::string& text) {
  std::string t = text;
  double sign = 1.0;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    sign = t[0] == '-' ? -1.0 : 1.0;
    t = t.substr(1);
  }
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  if (t == "x") {
    v.x() = sign;
  } else if (t == "y") {
    v.y() = sign;
  } else if (t == "z") {
    v.z() = sign;
  } else {
    config.Fail(key, "expected a sensor axis such as +z or -x, got '" + text + "'");
  }
  return v;
}

ins::InsOptions ReadInsOptions(common::Config* c) {
  ins::InsOptions o;
  using common::DegToRad;
  // The IMU file.
  ins::ImuFileOptions& f = o.file;
  f.format = c->GetString("ins.imu_file.format", f.format);
  f.time_column = c->GetString("ins.imu_file.time_column", f.time_column);
  GetNames3(c, "ins.imu_file.gyro_columns", f.gyro_columns);
  GetNames3(c, "ins.imu_file.accel_columns", f.accel_columns);
  f.time_scale = c->GetDouble("ins.imu_file.time_scale", f.time_scale);
  f.gyro_unit = c->GetString("ins.imu_file.gyro_unit", f.gyro_unit);
  f.accel_unit = c->GetString("ins.imu_file.accel_unit", f.accel_unit);
  f.skip_rows = c->GetInt("ins.imu_file.skip_rows", f.skip_rows);
  f.heading_column = c->GetString("ins.imu_file.heading_column", f.heading_column);
  f.heading_unit = c->GetString("ins.imu_file.heading_unit", f.heading_unit);
  f.gyro_limit_radps = DegToRad(c->GetDouble("ins.imu_file.gyro_limit_dps", 2000.0));
  f.accel_limit_mps2 = c->GetDouble("ins.imu_file.accel_limit_mps2", f.accel_limit_mps2);
  f.drop_saturated = c->GetBool("ins.imu_file.drop_saturated", f.drop_saturated);
  f.max_gap_s = c->GetDouble("ins.imu_file.max_gap_s", f.max_gap_s);

  // Mounting.
  ins::MountingOptions& m = o.mounting;
  if (c->IsList("ins.mounting.axle_axis")) {
    // A measured direction (e.g. the mean rotation axis of the gyro while rolling, when the
    // sensor sits tilted on the wheel): normalised here.
    const Eigen::Vector3d a = GetVector3(c, "ins.mounting.axle_axis", Eigen::Vector3d::UnitZ());
    if (!(a.norm() > 0.5 && a.norm() < 2.0)) {
      c->Fail("ins.mounting.axle_axis", "a direction [x, y, z] needs a length near 1 (got " +
                                            common::Format("%.6g", a.norm()) + ")");
    }
    m.axle_axis = a.normalized();
  } else {
    m.axle_axis = ParseAxis(*c, "ins.mounting.axle_axis",
                            c->GetString("ins.mounting.axle_axis", "+z"));
  }
  m.lever_arm_m = GetVector3(c, "ins.mounting.lever_arm_m", m.lever_arm_m);
  m.wheel_radius_m = c->GetDouble("ins.mounting.wheel_radius_m", m.wheel_radius_m);
  m.wheel_radius_scale_std =
      c->GetDouble("ins.mounting.wheel_radius_scale_std", m.wheel_radius_scale_std);

  // Sensor error model, converted to SI.
  ins::ImuErrorOptions& e = o.imu;
  e.rate_hz = c->GetDouble("ins.imu.rate_hz", e.rate_hz);
  e.gyro_arw = DegToRad(c->GetDouble("ins.imu.gyro_arw_deg_per_sqrt_h", 0.24)) / 60.0;
  e.accel_vrw = c->GetDouble("ins.imu.accel_vrw_mps_per_sqrt_h", 0.24) / 60.0;
  e.gyro_bias_std = DegToRad(c->GetDouble("ins.imu.gyro_bias_deg_per_h", 10.0)) / 3600.0;
  e.accel_bias_std = c->GetDouble("ins.imu.accel_bias_mgal", 1000.0) * 1e-5;
  e.gyro_scale_std = c->GetDouble("ins.imu.gyro_scale_ppm", 1000.0) * 1e-6;
  e.accel_scale_std = c->GetDouble("ins.imu.accel_scale_ppm", 1000.0) * 1e-6;
  e.correlation_time_s = c->GetDouble("ins.imu.correlation_time_h", 1.0) * 3600.0;

  // Alignment.
  ins::AlignmentOptions& a = o.alignment;
  a.static_duration_s = GetNumberOr(c, "ins.alignment.static_duration_s", "auto", kNaN);
  a.min_static_s = c->GetDouble("ins.alignment.min_static_s", a.min_static_s);
  a.motion_threshold_radps =
      DegToRad(c->GetDouble("ins.alignment.motion_threshold_dps", 17.0));
  const double heading_deg = GetNumberOr(c, "ins.alignment.initial_heading_deg", "auto", 0.0);
  a.initial_heading_auto = std::isnan(heading_deg);
  a.initial_heading_rad = a.initial_heading_auto ? 0.0 : DegToRad(heading_deg);
  ins::HeadingTrackOptions& ht = a.heading_track;
  ht.file = c->GetString("ins.alignment.heading_track.file", ht.file);
  ht.latitude_column = c->GetString("ins.alignment.heading_track.latitude_column", ht.latitude_column);
  ht.longitude_column =
      c->GetString("ins.alignment.heading_track.longitude_column", ht.longitude_column);
  ht.north_column = c->GetString("ins.alignment.heading_track.north_column", ht.north_column);
  ht.east_column = c->GetString("ins.alignment.heading_track.east_column", ht.east_column);
  ht.distance_m = c->GetDouble("ins.alignment.heading_track.distance_m", ht.distance_m);
  ht.max_deviation_m =
      c->GetDouble("ins.alignment.heading_track.max_deviation_m", ht.max_deviation_m);
  a.attitude_std_rad = DegToRad(c->GetDouble("ins.alignment.attitude_std_deg", 0.1));
  a.heading_std_rad = DegToRad(c->GetDouble("ins.alignment.heading_std_deg", 0.1));
  a.tilt_from_accel_bias = c->GetBool("ins.alignment.tilt_from_accel_bias", a.tilt_from_accel_bias);
  const double latitude_deg = GetNumberOr(c, "ins.alignment.latitude_deg", "none", kNaN);
  a.latitude_rad = std::isnan(latitude_deg) ? kNaN : DegToRad(latitude_deg);
  a.gravity_mps2 = c->GetDouble("ins.alignment.gravity_mps2", a.gravity_mps2);

  // Updates.
  ins::UpdateOptions& u = o.update;
  u.interval_s = c->GetDouble("ins.update.interval_s", u.interval_s);
  u.speed_window_s = c->GetDouble("ins.update.speed_window_s", u.speed_window_s);
  u.speed_std_mps = c->GetDouble("ins.update.speed_std_mps", u.speed_std_mps);
  u.nhc_std_mps = c->GetDouble("ins.update.nhc_std_mps", u.nhc_std_mps);

  // Outputs.
  ins::DrOutputOptions& d = o.output;
  d.row_spacing_m = c->GetDouble("ins.output.row_spacing_m", d.row_spacing_m);
  d.roll_lowpass_order = c->GetInt("ins.output.roll_lowpass_order", d.roll_lowpass_order);
  d.roll_lowpass_cutoff = c->GetDouble("ins.output.roll_lowpass_cutoff", d.roll_lowpass_cutoff);
  d.roll_sign = c->GetDouble("ins.output.roll_sign", d.roll_sign);
  d.navigation_rate_hz = c->GetDouble("ins.output.navigation_rate_hz", d.navigation_rate_hz);

  try {
    o.Validate();
  } catch (const common::ConfigError& err) {
    throw common::ConfigError(c->source() + ": " + err.what());
  }
  return o;
}

}  // namespace wheelslam::apps
