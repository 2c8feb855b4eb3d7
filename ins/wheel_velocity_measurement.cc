#include "ins/wheel_velocity_measurement.h"

#include <Eigen/Dense>

#include "ins/wheel_ins.h"

namespace wheelslam::ins {

namespace {

// The attitude block of H (h = C_nv v_c, v_c = v + u): y = -C a rotates with phi (dy = phi x y);
// x = unit(y x down) and z = x x y follow; u = C (w x l) rotates too.
Eigen::Matrix3d AttitudeJacobian(const VehicleAxes& ax, const Eigen::Vector3d& v_c,
                                 const Eigen::Vector3d& u) {
  const Eigen::Vector3d down(0.0, 0.0, 1.0);
  const Eigen::Vector3d w_raw = ax.y.cross(down);
  const Eigen::Matrix3d Px =
      (Eigen::Matrix3d::Identity() - ax.x * ax.x.transpose()) / w_raw.norm();
  const Eigen::Matrix3d dx_dphi = Px * Skew(down) * Skew(ax.y);  // dx = (..) phi
  const Eigen::Matrix3d dy_dphi = -Skew(ax.y);                   // dy = phi x y
  const Eigen::Matrix3d dz_dphi = -Skew(ax.y) * dx_dphi + Skew(ax.x) * dy_dphi;
  const Eigen::Matrix3d du_dphi = -Skew(u);                      // du = phi x u
  Eigen::Matrix3d H_phi;
  H_phi.row(0) = v_c.transpose() * dx_dphi + ax.x.transpose() * du_dphi;
  H_phi.row(1) = v_c.transpose() * dy_dphi + ax.y.transpose() * du_dphi;
  H_phi.row(2) = v_c.transpose() * dz_dphi + ax.z.transpose() * du_dphi;
  return H_phi;
}

}  // namespace

WheelVelocityMeasurement MeasureWheelVelocity(const std::vector<ImuSample>& s, size_t k,
                                              long half_window, const NavState& x,
                                              const MountingOptions& mounting,
                                              double radius_scale) {
  const Eigen::Vector3d& axle = mounting.axle_axis;
  const Eigen::Vector3d& lever = mounting.lever_arm_m;
  const double r_wheel = mounting.wheel_radius_m;
  const Eigen::Vector3d down(0.0, 0.0, 1.0);
  WheelVelocityMeasurement m;
  // The wheel speed: the axle rate over samples k-m+1 .. k+m (mean-rate intervals centred on
  // t_k); the lever-arm rate: samples k and k+1 (centred on t_k).
  Eigen::Vector3d raw_mean = Eigen::Vector3d::Zero();
  for (long j = static_cast<long>(k) - half_window + 1; j <= static_cast<long>(k) + half_window;
       ++j) {
    raw_mean += s[j].gyro;
  }
  raw_mean /= static_cast<double>(2 * half_window);
  const Eigen::Vector3d raw_c = 0.5 * (s[k].gyro + s[k + 1].gyro);
  const Eigen::Vector3d w_c = raw_c - x.gyro_bias - x.gyro_scale.cwiseProduct(raw_c);
  const Eigen::Vector3d w_mean = raw_mean - x.gyro_bias - x.gyro_scale.cwiseProduct(raw_mean);
  m.gyro_centred = w_c;

  const Eigen::Matrix3d& C = x.C_bn;
  const VehicleAxes ax = ComputeVehicleAxes(C, axle);
  const Eigen::Vector3d u = C * w_c.cross(lever);
  const Eigen::Vector3d v_c = x.v + u;
  Eigen::Matrix3d C_nv;
  C_nv.row(0) = ax.x.transpose();
  C_nv.row(1) = ax.y.transpose();
  C_nv.row(2) = ax.z.transpose();
  const Eigen::Vector3d h = C_nv * v_c;
  // The wheel speed is r times the wheel's spin relative to the vehicle, not the whole rate
  // about the axle: in a turn on a banked road the yaw rate has a component sin(bank) psi'
  // along the tilted axle (on the robot's 0.6 m U-turns with 1 deg crown: r psi' sin(bank)
  // = 0.28 % of the speed, which the filter otherwise explains as a 2800 ppm yaw-gyro scale
  // factor through the centripetal acceleration). The vehicle's yaw rate (about down) and
  // roll rate (about x) are both perpendicular to the axle's horizontal part h, so
  // spin = (C w) . h / |h|^2 (the vehicle's pitch rate is not separable from the spin).
  const Eigen::Vector3d a_n = C * axle;
  const Eigen::Vector3d h_axle = a_n - a_n.z() * down;
  const Eigen::Vector3d g_axle = C.transpose() * h_axle / h_axle.squaredNorm();
  // The radius in use: the configured one, times (1 + k) with the radius-scale state.
  const double r_eff = r_wheel * (1.0 + radius_scale);
  const double spin = g_axle.dot(w_mean);
  const Eigen::Vector3d z(r_eff * spin, 0.0, 0.0);
  m.innovation = z - h;

  m.H_v = C_nv;
  m.H_phi = AttitudeJacobian(ax, v_c, u);
  // Gyro errors: w = raw - bg - sg .* raw enters u (du/dbg = C [l x]) and the measured speed.
  const Eigen::Matrix3d du_dbg = C * Skew(lever);
  m.H_bg = C_nv * du_dbg;
  m.H_sg = C_nv * du_dbg * raw_c.asDiagonal();
  m.H_bg.row(0) += r_eff * g_axle.transpose();
  m.H_sg.row(0) += r_eff * g_axle.cwiseProduct(raw_mean).transpose();
  // The radius scale enters the measured speed only: z = r (1 + k) spin, so H = -r spin.
  // It is told apart from the axle gyro's scale factor (which scales the speed the same
  // way) because that one also turns the wheel angle the INS integrates, which gravity in
  // the rotating accelerometers shows; and the INS's own velocity change (accelerometers
  // whose biases the rotation averages out) is compared with r (1 + k) spin whenever the
  // speed changes.
  m.H_k = -r_wheel * spin;
  return m;
}

}  // namespace wheelslam::ins
