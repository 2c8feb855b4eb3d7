#include "apps/imu_synthesis_options.h"

#include <cmath>

#include "apps/ins_options.h"
#include "common/angles.h"
#include "common/error.h"
#include "common/trajectory_io.h"

namespace wheelslam::apps {
namespace {

// "+z" for a sensor axis, else the direction as a list (ins.mounting.axle_axis takes both).
std::string AxisText(const Eigen::Vector3d& a) {
  const char* names = "xyz";
  for (int i = 0; i < 3; ++i) {
    if (std::abs(std::abs(a[i]) - 1.0) < 1e-12) {
      return "\"" + std::string(a[i] > 0 ? "+" : "-") + names[i] + "\"";
    }
  }
  return common::Format("[%.17g, %.17g, %.17g]", a.x(), a.y(), a.z());
}

}  // namespace

simulation::ImuSynthesisOptions ReadImuSynthesisOptions(common::Config* c) {
  simulation::ImuSynthesisOptions o;
  o.rate_hz = c->GetDouble("imu.rate_hz", o.rate_hz);
  o.substeps = c->GetInt("imu.substeps", o.substeps);
  o.static_start_s = c->GetDouble("imu.static_start_s", o.static_start_s);
  o.static_end_s = c->GetDouble("imu.static_end_s", o.static_end_s);
  o.axle_axis = ParseAxis(*c, "imu.axle_axis", c->GetString("imu.axle_axis", "+z"));
  {
    const std::string key = "imu.lever_arm_m";
    const std::optional<YAML::Node> list = c->GetList(key);
    if (list) {
      if (list->size() != 3) c->Fail(key, "expected 3 numbers, e.g. [0.02, -0.01, 0.005]");
      for (int i = 0; i < 3; ++i) {
        try {
          o.lever_arm_m[i] = (*list)[i].as<double>();
        } catch (const YAML::Exception&) {
          c->Fail(key, "element " + std::to_string(i) + " is not a number");
        }
      }
    } else {
      YAML::Node e(YAML::NodeType::Sequence);
      for (int i = 0; i < 3; ++i) e.push_back(o.lever_arm_m[i]);
      c->RecordEffective(key, e);
    }
  }
  o.initial_wheel_angle_deg = c->GetDouble("imu.initial_wheel_angle_deg", o.initial_wheel_angle_deg);
  o.gravity_mps2 = c->GetDouble("imu.gravity_mps2", o.gravity_mps2);
  o.gyro_arw_deg_per_sqrt_h = c->GetDouble("imu.gyro_arw_deg_per_sqrt_h", o.gyro_arw_deg_per_sqrt_h);
  o.accel_vrw_mps_per_sqrt_h =
      c->GetDouble("imu.accel_vrw_mps_per_sqrt_h", o.accel_vrw_mps_per_sqrt_h);
  o.gyro_bias_deg_per_h = c->GetDouble("imu.gyro_bias_deg_per_h", o.gyro_bias_deg_per_h);
  o.accel_bias_mgal = c->GetDouble("imu.accel_bias_mgal", o.accel_bias_mgal);
  o.gyro_scale_ppm = c->GetDouble("imu.gyro_scale_ppm", o.gyro_scale_ppm);
  o.accel_scale_ppm = c->GetDouble("imu.accel_scale_ppm", o.accel_scale_ppm);
  o.correlation_time_h = c->GetDouble("imu.correlation_time_h", o.correlation_time_h);
  try {
    o.Validate();
  } catch (const common::ConfigError& e) {
    throw common::ConfigError(c->source() + ": " + e.what());
  }
  return o;
}

std::string InsConfigForSimulation(const simulation::Scenario& sc,
                                   const simulation::ImuSynthesisOptions& o,
                                   double initial_heading_rad) {
  // A clean sensor still gets small noise densities in the filter (a filter with zero process
  // noise trusts its prediction forever).
  const auto at_least = [](double v, double floor) { return std::max(v, floor); };
  std::string y;
  y += "# wheelslam simulate --imu: the ins config of the simulated wheel IMU (imu.bin).\n";
  y += "ins:\n";
  y += "  imu_file:\n    format: binary\n";
  y += "  mounting:\n";
  y += "    axle_axis: " + AxisText(o.axle_axis) + "\n";
  y += common::Format("    lever_arm_m: [%.17g, %.17g, %.17g]\n", o.lever_arm_m.x(),
                      o.lever_arm_m.y(), o.lever_arm_m.z());
  y += common::Format("    wheel_radius_m: %.17g\n", sc.vehicle.wheel_radius_m);
  y += "  imu:\n";
  y += common::Format("    rate_hz: %.17g\n", o.rate_hz);
  y += common::Format("    gyro_arw_deg_per_sqrt_h: %.17g\n", at_least(o.gyro_arw_deg_per_sqrt_h, 0.01));
  y += common::Format("    accel_vrw_mps_per_sqrt_h: %.17g\n", at_least(o.accel_vrw_mps_per_sqrt_h, 0.01));
  y += common::Format("    gyro_bias_deg_per_h: %.17g\n", at_least(o.gyro_bias_deg_per_h, 0.1));
  y += common::Format("    accel_bias_mgal: %.17g\n", at_least(o.accel_bias_mgal, 10.0));
  y += common::Format("    gyro_scale_ppm: %.17g\n", at_least(o.gyro_scale_ppm, 10.0));
  y += common::Format("    accel_scale_ppm: %.17g\n", at_least(o.accel_scale_ppm, 10.0));
  y += common::Format("    correlation_time_h: %.17g\n", o.correlation_time_h);
  y += "  alignment:\n";
  y += common::Format("    initial_heading_deg: %.17g\n", common::RadToDeg(initial_heading_rad));
  y += "    heading_std_deg: 0.001       # the initial heading above is the true one\n";
  y += common::Format("    gravity_mps2: %.17g\n", o.gravity_mps2);
  y += common::Format("    min_static_s: %.17g\n", std::min(5.0, std::max(0.5, o.static_start_s - 1.0)));
  y += "  output:\n";
  y += common::Format("    row_spacing_m: %.17g\n", sc.row_spacing_m);
  return y;
}

}  // namespace wheelslam::apps
