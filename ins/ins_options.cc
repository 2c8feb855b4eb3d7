#include "ins/ins_options.h"

#include <cmath>

#include "common/error.h"

namespace wheelslam::ins {
namespace {

void Check(bool ok, const std::string& key, double value, const std::string& rule) {
  if (!ok) {
    throw common::ConfigError("key ins." + key + ": " + std::to_string(value) + ": " + rule);
  }
}

}  // namespace

void InsOptions::Validate() const {
  file.Validate("ins.imu_file.");
  Check(std::abs(mounting.axle_axis.norm() - 1.0) < 1e-9, "mounting.axle_axis",
        mounting.axle_axis.norm(), "must be a unit axis such as +z or -x");
  Check(mounting.lever_arm_m.cwiseAbs().maxCoeff() <= 1.0, "mounting.lever_arm_m",
        mounting.lever_arm_m.cwiseAbs().maxCoeff(), "each component must be within +-1 m");
  Check(mounting.wheel_radius_m > 0.0 && mounting.wheel_radius_m <= 2.0, "mounting.wheel_radius_m",
        mounting.wheel_radius_m, "must be in (0, 2]");
  Check(mounting.wheel_radius_scale_std >= 0.0 && mounting.wheel_radius_scale_std <= 0.2,
        "mounting.wheel_radius_scale_std", mounting.wheel_radius_scale_std,
        "must be in [0, 0.2] (a fraction of the radius; 0 = no radius-scale state)");
  Check(imu.rate_hz > 0.0 && imu.rate_hz <= 10000.0, "imu.rate_hz", imu.rate_hz,
        "must be in (0, 10000]");
  Check(imu.gyro_arw >= 0.0, "imu.gyro_arw_deg_per_sqrt_h", imu.gyro_arw, "must be >= 0");
  Check(imu.accel_vrw >= 0.0, "imu.accel_vrw_mps_per_sqrt_h", imu.accel_vrw, "must be >= 0");
  Check(imu.gyro_bias_std >= 0.0, "imu.gyro_bias_deg_per_h", imu.gyro_bias_std, "must be >= 0");
  Check(imu.accel_bias_std >= 0.0, "imu.accel_bias_mgal", imu.accel_bias_std, "must be >= 0");
  Check(imu.gyro_scale_std >= 0.0, "imu.gyro_scale_ppm", imu.gyro_scale_std, "must be >= 0");
  Check(imu.accel_scale_std >= 0.0, "imu.accel_scale_ppm", imu.accel_scale_std, "must be >= 0");
  Check(imu.correlation_time_s > 0.0, "imu.correlation_time_h", imu.correlation_time_s,
        "must be > 0");
  const AlignmentOptions& a = alignment;
  Check(std::isnan(a.static_duration_s) || a.static_duration_s > 0.0,
        "alignment.static_duration_s", a.static_duration_s, "must be > 0 or auto");
  Check(a.min_static_s > 0.0, "alignment.min_static_s", a.min_static_s, "must be > 0");
  Check(a.motion_threshold_radps > 0.0, "alignment.motion_threshold_dps", a.motion_threshold_radps,
        "must be > 0");
  Check(std::isfinite(a.initial_heading_rad), "alignment.initial_heading_deg",
        a.initial_heading_rad, "must be finite");
  a.heading_track.Validate("ins.alignment.heading_track.");
  if (a.initial_heading_auto && file.heading_column.empty() && a.heading_track.file.empty()) {
    throw common::ConfigError(
        "key ins.alignment.initial_heading_deg: auto needs a heading source: "
        "ins.imu_file.heading_column (a heading column of the IMU CSV) or "
        "ins.alignment.heading_track.file (a position track)");
  }
  Check(a.attitude_std_rad > 0.0, "alignment.attitude_std_deg", a.attitude_std_rad, "must be > 0");
  Check(a.heading_std_rad > 0.0, "alignment.heading_std_deg", a.heading_std_rad, "must be > 0");
  Check(std::isnan(a.latitude_rad) || std::abs(a.latitude_rad) <= 1.5707963267948966,
        "alignment.latitude_deg", a.latitude_rad, "must be in [-90, 90] deg or none");
  Check(a.gravity_mps2 >= 9.7 && a.gravity_mps2 <= 9.9, "alignment.gravity_mps2", a.gravity_mps2,
        "must be in [9.7, 9.9]");
  Check(update.interval_s > 0.0, "update.interval_s", update.interval_s, "must be > 0");
  Check(update.speed_window_s >= 0.0, "update.speed_window_s", update.speed_window_s,
        "must be >= 0");
  Check(update.speed_std_mps > 0.0, "update.speed_std_mps", update.speed_std_mps, "must be > 0");
  Check(update.nhc_std_mps > 0.0, "update.nhc_std_mps", update.nhc_std_mps, "must be > 0");
  Check(output.row_spacing_m > 0.0 && output.row_spacing_m <= 10.0, "output.row_spacing_m",
        output.row_spacing_m, "must be in (0, 10]");
  Check(output.roll_lowpass_order == 0 ||
            (output.roll_lowpass_order >= 2 && output.roll_lowpass_order <= 8 &&
             output.roll_lowpass_order % 2 == 0),
        "output.roll_lowpass_order", output.roll_lowpass_order, "must be 0 or even in 2..8");
  Check(output.roll_lowpass_cutoff > 0.0 && output.roll_lowpass_cutoff < 1.0,
        "output.roll_lowpass_cutoff", output.roll_lowpass_cutoff, "must be in (0, 1)");
  Check(output.roll_sign == 1.0 || output.roll_sign == -1.0, "output.roll_sign", output.roll_sign,
        "must be 1 or -1");
  Check(output.navigation_rate_hz >= 0.0, "output.navigation_rate_hz", output.navigation_rate_hz,
        "must be >= 0");
}

}  // namespace wheelslam::ins
