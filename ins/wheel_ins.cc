#include "ins/wheel_ins.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "common/angles.h"
#include "common/error.h"
#include "common/trajectory_io.h"

namespace wheelslam::ins {
namespace {

// kK: the wheel-radius scale error, the 22nd state (only with mounting.wheel_radius_scale_std > 0;
// without it the filter is the 21-state one, the same code instantiated for N = 21).
enum : int { kP = 0, kV = 3, kPhi = 6, kBg = 9, kBa = 12, kSg = 15, kSa = 18, kK = 21 };

constexpr double kEarthRate = 7.292115e-5;  // [rad/s]

Eigen::Matrix3d RotZ(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), -std::sin(a), 0.0, std::sin(a), std::cos(a), 0.0, 0.0, 0.0, 1.0;
  return R;
}

// C_bn of roll, pitch, yaw (ZYX).
Eigen::Matrix3d EulerToCbn(double roll, double pitch, double yaw) {
  Eigen::Matrix3d Ry, Rx;
  Ry << std::cos(pitch), 0.0, std::sin(pitch), 0.0, 1.0, 0.0, -std::sin(pitch), 0.0,
      std::cos(pitch);
  Rx << 1.0, 0.0, 0.0, 0.0, std::cos(roll), -std::sin(roll), 0.0, std::sin(roll), std::cos(roll);
  return RotZ(yaw) * Ry * Rx;
}

Eigen::Vector3d EarthRate(const AlignmentOptions& a) {
  if (!std::isfinite(a.latitude_rad)) return Eigen::Vector3d::Zero();
  return kEarthRate * Eigen::Vector3d(std::cos(a.latitude_rad), 0.0, -std::sin(a.latitude_rad));
}

// The error-state transition over the samples since the last update, kept as blocks:
// Phi = [[A (9x9), B (9x12)], [0, d I12]]; the sensor errors are first-order Gauss-Markov with
// one correlation time, so their block is the scalar decay d times the identity.
struct Transition {
  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
  Eigen::Matrix<double, 9, 12> B = Eigen::Matrix<double, 9, 12>::Zero();
  double d = 1.0;
  double elapsed = 0.0;

  // Phi_k = I + F dt with the error dynamics
  //   dp' = dv;  dv' = -[f_n x] phi - C dba - C diag(f) dsa;  phi' = -[w_ie x] phi - C dbg
  //   - C diag(w) dsg;  sensor errors' = -x / tau.   Phi <- Phi_k Phi.
  void Step(const Eigen::Matrix3d& C, const Eigen::Vector3d& f, const Eigen::Vector3d& w,
            const Eigen::Vector3d& w_ie, double dt, double tau) {
    const Eigen::Matrix3d Sf = Skew(C * f);
    const Eigen::Matrix3d Sw = Skew(w_ie);
    // Rows of F_A X: p <- X_v, v <- -[f x] X_phi, phi <- -[w_ie x] X_phi.
    Eigen::Matrix<double, 9, 9> dA;
    dA.block<3, 9>(0, 0) = A.block<3, 9>(3, 0);
    dA.block<3, 9>(3, 0) = -Sf * A.block<3, 9>(6, 0);
    dA.block<3, 9>(6, 0) = -Sw * A.block<3, 9>(6, 0);
    Eigen::Matrix<double, 9, 12> dB;
    dB.block<3, 12>(0, 0) = B.block<3, 12>(3, 0);
    dB.block<3, 12>(3, 0) = -Sf * B.block<3, 12>(6, 0);
    dB.block<3, 12>(6, 0) = -Sw * B.block<3, 12>(6, 0);
    // F_B D: columns bg 0, ba 3, sg 6, sa 9 of the sensor block.
    dB.block<3, 3>(3, 3) -= d * C;
    dB.block<3, 3>(3, 9) -= d * C * f.asDiagonal();
    dB.block<3, 3>(6, 0) -= d * C;
    dB.block<3, 3>(6, 6) -= d * C * w.asDiagonal();
    A += dt * dA;
    B += dt * dB;
    d *= std::exp(-dt / tau);
    elapsed += dt;
  }
};

struct Corrected {
  Eigen::Vector3d gyro, accel;
};

Corrected Correct(const ImuSample& s, const NavState& x) {
  return {s.gyro - x.gyro_bias - x.gyro_scale.cwiseProduct(s.gyro),
          s.accel - x.accel_bias - x.accel_scale.cwiseProduct(s.accel)};
}

}  // namespace

VehicleAxes ComputeVehicleAxes(const Eigen::Matrix3d& C_bn, const Eigen::Vector3d& axle_b) {
  VehicleAxes v;
  v.y = -(C_bn * axle_b);
  const Eigen::Vector3d down(0.0, 0.0, 1.0);
  v.x = v.y.cross(down).normalized();
  v.z = v.x.cross(v.y);
  v.heading = std::atan2(v.x.y(), v.x.x());
  v.roll = std::asin(std::clamp(v.y.z(), -1.0, 1.0));
  return v;
}

Alignment AlignStatic(const ImuData& data, const InsOptions& options) {
  const std::vector<ImuSample>& s = data.samples;
  const AlignmentOptions& ao = options.alignment;
  const Eigen::Vector3d& axle = options.mounting.axle_axis;
  const double t0 = s.front().time;
  size_t end = 0;
  if (std::isfinite(ao.static_duration_s)) {
    while (end < s.size() && s[end].time - t0 < ao.static_duration_s) ++end;
    if (end == s.size()) {
      throw common::DataError(data.source + ": alignment.static_duration_s " +
                              common::Format("%.2f", ao.static_duration_s) +
                              " s is longer than the record");
    }
  } else {
    // The wheel turns when the mean axle rate over 0.2 s exceeds the threshold.
    size_t first_moving = s.size();
    double sum = 0.0;
    size_t a = 0;
    for (size_t i = 0; i < s.size(); ++i) {
      sum += axle.dot(s[i].gyro);
      while (s[i].time - s[a].time > 0.2) sum -= axle.dot(s[a++].gyro);
      if (std::abs(sum / static_cast<double>(i - a + 1)) > ao.motion_threshold_radps) {
        first_moving = a;
        break;
      }
    }
    const double t_move = first_moving < s.size() ? s[first_moving].time : s.back().time;
    while (end < s.size() && s[end].time < t_move - 0.5) ++end;
    if (s[end == 0 ? 0 : end - 1].time - t0 < ao.min_static_s) {
      const long row = data.rows.empty() ? 0 : data.rows[std::min(first_moving, s.size() - 1)];
      throw common::DataError(
          data.source + ": no static start: the wheel turns at row " + std::to_string(row) +
          common::Format(" (%.2f s after the first sample); the alignment needs %.1f s standing "
                         "still (alignment.min_static_s)",
                         t_move - t0, ao.min_static_s));
    }
  }
  Alignment al;
  al.static_samples = end;
  al.duration_s = s[end - 1].time - t0;
  Eigen::Vector3d w = Eigen::Vector3d::Zero(), f = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < end; ++i) {
    w += s[i].gyro;
    f += s[i].accel;
  }
  w /= static_cast<double>(end);
  f /= static_cast<double>(end);
  al.mean_specific_force = f;
  const double roll = std::atan2(-f.y(), -f.z());
  const double pitch = std::atan2(f.x(), std::hypot(f.y(), f.z()));
  Eigen::Matrix3d C = EulerToCbn(roll, pitch, 0.0);
  const VehicleAxes axes0 = [&] {
    const Eigen::Vector3d y = -(C * axle);
    if (std::abs(y.z()) > std::cos(common::DegToRad(30.0))) {
      throw common::ConfigError(
          "key ins.mounting.axle_axis: the axle is within 30 deg of vertical at the static start "
          "of " + data.source + " (check the axle axis and its sign)");
    }
    return ComputeVehicleAxes(C, axle);
  }();
  al.initial_heading = ao.initial_heading_rad;
  if (ao.initial_heading_auto) {
    if (!data.heading.empty()) {
      al.initial_heading = CircularMean(data.heading, 0, end);
      al.heading_source = "imu_file.heading_column";
    } else if (!ao.heading_track.file.empty()) {
      // The chord's direction alone (RunWheelIns then compares it with its own track's chord
      // of the same length, which a start on a curve needs).
      al.track = HeadingFromTrack(ao.heading_track);
      al.initial_heading = al.track.heading_rad;
      al.heading_source = "heading_track " + ao.heading_track.file;
    } else {
      throw common::ConfigError(
          "key ins.alignment.initial_heading_deg: auto, but " + data.source +
          " has no heading column and no ins.alignment.heading_track.file is given");
    }
  }
  C = RotZ(al.initial_heading - axes0.heading) * C;
  al.C_bn = C;
  al.gyro_bias = w - C.transpose() * EarthRate(ao);
  return al;
}

namespace {
InsResult RunFilter(const ImuData& data, const InsOptions& options);
}  // namespace

InsResult RunWheelIns(const ImuData& data, const InsOptions& options) {
  const AlignmentOptions& ao = options.alignment;
  if (!ao.initial_heading_auto || !data.heading.empty() || ao.heading_track.file.empty()) {
    return RunFilter(data, options);
  }
  // Heading from a position track: the heading is not observable, so the whole solution turns
  // with the initial heading about the start (up to the Earth rate's minute effect). Run once
  // from heading 0, find where the wheel centre first gets distance_m from its start, and turn
  // the start by the difference between the track's chord of that length and this one. Matched
  // by chord length, not by time: no clock offset is needed, and a start on a curve (the
  // vehicle pulling out) is handled, since both chords see the same curve.
  const TrackHeading track = HeadingFromTrack(ao.heading_track);
  InsOptions first = options;
  first.alignment.initial_heading_auto = false;
  first.alignment.initial_heading_rad = 0.0;
  const InsResult zero = RunFilter(data, first);
  const Eigen::Vector3d p0 = zero.navigation.front().p;
  double ins_chord = std::numeric_limits<double>::quiet_NaN();
  for (const NavRecord& r : zero.navigation) {
    const Eigen::Vector2d d(r.p.x() - p0.x(), r.p.y() - p0.y());
    if (d.norm() >= track.length_m) {
      ins_chord = std::atan2(d.y(), d.x());
      break;
    }
  }
  if (std::isnan(ins_chord)) {
    throw common::DataError(data.source + ": the wheel never gets " +
                            common::Format("%.1f m", track.length_m) +
                            " from its start, the heading track's first straight "
                            "(alignment.heading_track.distance_m)");
  }
  InsOptions second = first;
  second.alignment.initial_heading_rad = common::WrapAngle(track.heading_rad - ins_chord);
  InsResult result = RunFilter(data, second);
  result.summary.alignment.heading_source = "heading_track " + ao.heading_track.file;
  result.summary.alignment.track = track;
  return result;
}

namespace {
template <int N>
InsResult RunFilterN(const ImuData& data, const InsOptions& options) {
  static_assert(N == 21 || N == 22, "21 states, or 22 with the wheel-radius scale");
  constexpr bool kRadius = N == 22;
  using MatrixN = Eigen::Matrix<double, N, N>;
  using Matrix3xN = Eigen::Matrix<double, 3, N>;
  using VectorN = Eigen::Matrix<double, N, 1>;
  const std::vector<ImuSample>& s = data.samples;
  const size_t n = s.size();
  const MountingOptions& mo = options.mounting;
  const ImuErrorOptions& io = options.imu;
  const UpdateOptions& uo = options.update;
  const Eigen::Vector3d& axle = mo.axle_axis;
  const Eigen::Vector3d& lever = mo.lever_arm_m;
  const double r_wheel = mo.wheel_radius_m;
  const Eigen::Vector3d gravity_n(0.0, 0.0, options.alignment.gravity_mps2);
  const Eigen::Vector3d w_ie = EarthRate(options.alignment);
  const double tau = io.correlation_time_s;

  InsResult result;
  InsSummary& summary = result.summary;
  summary.alignment = AlignStatic(data, options);
  NavState x;
  x.time = s.front().time;
  x.C_bn = summary.alignment.C_bn;
  x.gyro_bias = summary.alignment.gyro_bias;
  x.p = -(x.C_bn * lever);  // the wheel centre starts at the origin

  MatrixN P = MatrixN::Zero();
  const auto set_block = [&P](int i, double std) {
    P.template block<3, 3>(i, i) = std * std * Eigen::Matrix3d::Identity();
  };
  // No initial position uncertainty: the origin is the wheel centre at the start, by definition
  // (a 1 cm std here was half the smaller axis of the position covariance after a 700 m lap of
  // the simulated drives, whose errors on that axis are about 1 cm).
  set_block(kP, 0.0);
  set_block(kV, 0.01);
  P(kPhi, kPhi) = P(kPhi + 1, kPhi + 1) = std::pow(options.alignment.attitude_std_rad, 2);
  P(kPhi + 2, kPhi + 2) = std::pow(options.alignment.heading_std_rad, 2);
  // The gyro bias starts at the static start's mean rate, so its uncertainty is what that mean
  // leaves, not the bias instability: the static mean of T seconds of white noise (ARW) has std
  // ARW / sqrt(T); combined with the prior (the bias instability) the variance is
  // sb^2 ARW^2 / (ARW^2 + sb^2 T). With the prior alone (10 deg/h where 10 s of the default
  // 0.24 deg/sqrt(h) leave 4.6 deg/h) the filter's heading and position stds were too large on
  // the simulated drives (tests PositionNeesIsConsistentOnSimulatedDrives,
  // StartsWithTheAlignmentsUncertainty).
  {
    const double sb2 = io.gyro_bias_std * io.gyro_bias_std;
    const double arw2 = io.gyro_arw * io.gyro_arw;
    const double T_static = std::max(0.0, summary.alignment.duration_s);
    const double var = arw2 > 0.0 ? sb2 * arw2 / (arw2 + sb2 * T_static) : 0.0;
    summary.alignment.gyro_bias_std_radps = std::sqrt(var);
    P.template block<3, 3>(kBg, kBg) = var * Eigen::Matrix3d::Identity();
  }
  set_block(kBa, io.accel_bias_std);
  // The alignment levels the sensor on the mean specific force, so the horizontal part of the
  // accelerometer bias becomes a tilt error: with C f = -g_n + C b, the estimate takes
  // phi x (0, 0, -g) = (C b)_horizontal, i.e. phi_N = (C b)_E / g, phi_E = -(C b)_N / g. Once the
  // wheel turns, the bias is seen (it turns with the sensor, gravity does not) and, correlated,
  // corrects the tilt with it. Without the correlation, a 10 mg bias prior (the WID configs)
  // leaves a 0.57 deg tilt error the filter believes to be 0.1 deg: in the vehicle frame it is a
  // steady g phi along x, which during the first acceleration from standstill is read as a
  // radius error (simulated: -4.7 % at 20 m against the true -1.5 %).
  if (options.alignment.tilt_from_accel_bias) {
    const double g = options.alignment.gravity_mps2;
    Eigen::Matrix<double, 2, 3> M = Eigen::Matrix<double, 2, 3>::Zero();
    M(0, 1) = 1.0 / g;
    M(1, 0) = -1.0 / g;
    const Eigen::Matrix<double, 2, 3> J = M * x.C_bn;  // d phi_NE / d b_a
    const double sb2 = io.accel_bias_std * io.accel_bias_std;
    P.template block<2, 2>(kPhi, kPhi) += sb2 * J * J.transpose();
    P.template block<2, 3>(kPhi, kBa) = sb2 * J;
    P.template block<3, 2>(kBa, kPhi) = sb2 * J.transpose();
  }
  set_block(kSg, io.gyro_scale_std);
  set_block(kSa, io.accel_scale_std);
  // The wheel-radius scale k (true radius = configured x (1 + k)): a random constant (a tyre's
  // rolling radius changes with pressure, load and wear, slowly against one drive), no process
  // noise; its prior is the configured std.
  double radius_scale = 0.0;
  if constexpr (kRadius) P(kK, kK) = std::pow(mo.wheel_radius_scale_std, 2);
  VectorN q = VectorN::Zero();  // noise densities per second
  q.template segment<3>(kV).setConstant(io.accel_vrw * io.accel_vrw);
  q.template segment<3>(kPhi).setConstant(io.gyro_arw * io.gyro_arw);
  q.template segment<3>(kBg).setConstant(2.0 * io.gyro_bias_std * io.gyro_bias_std / tau);
  q.template segment<3>(kBa).setConstant(2.0 * io.accel_bias_std * io.accel_bias_std / tau);
  q.template segment<3>(kSg).setConstant(2.0 * io.gyro_scale_std * io.gyro_scale_std / tau);
  q.template segment<3>(kSa).setConstant(2.0 * io.accel_scale_std * io.accel_scale_std / tau);
  const Eigen::Matrix3d R = Eigen::Vector3d(uo.speed_std_mps * uo.speed_std_mps,
                                            uo.nhc_std_mps * uo.nhc_std_mps,
                                            uo.nhc_std_mps * uo.nhc_std_mps)
                                .asDiagonal();
  const double nominal_dt = 1.0 / io.rate_hz;
  const long half_window =
      std::max(1L, std::lround(uo.speed_window_s / (2.0 * nominal_dt)));

  Transition phi;
  Increment prev;
  Track& track = result.track;
  track.time.reserve(n);
  track.distance.reserve(n);
  track.heading.reserve(n);
  track.roll.reserve(n);
  double distance = 0.0, forward_prev = 0.0, heading_prev = 0.0, nis_sum = 0.0;
  double next_nav = s.front().time;
  const double nav_step = options.output.navigation_rate_hz > 0.0
                              ? 1.0 / options.output.navigation_rate_hz
                              : 0.0;
  const Eigen::Vector3d down(0.0, 0.0, 1.0);

  const auto record = [&](size_t k, const Eigen::Vector3d& w_b, bool after_update) {
    const VehicleAxes ax = ComputeVehicleAxes(x.C_bn, axle);
    const Eigen::Vector3d u = x.C_bn * w_b.cross(lever);
    const Eigen::Vector3d v_c = x.v + u;
    const double forward = ax.x.dot(v_c);
    if (k > 0) distance += 0.5 * (forward + forward_prev) * (s[k].time - s[k - 1].time);
    forward_prev = forward;
    const double h = k == 0 ? ax.heading
                            : heading_prev + common::WrapAngle(ax.heading - heading_prev);
    heading_prev = h;
    track.time.push_back(s[k].time);
    track.distance.push_back(distance);
    track.heading.push_back(h);
    track.roll.push_back(ax.roll);
    summary.max_speed_mps = std::max(summary.max_speed_mps, std::abs(forward));
    const bool emit = nav_step == 0.0 || k == 0 || (after_update && s[k].time >= next_nav - 1e-9);
    if (!emit) return;
    next_nav = s[k].time + nav_step;
    NavRecord rec;
    rec.time = s[k].time;
    rec.p = x.p + x.C_bn * lever;
    rec.v = v_c;
    rec.roll = ax.roll;
    rec.heading = common::WrapAngle(ax.heading);
    const double vh = std::hypot(v_c.x(), v_c.y());
    rec.pitch = vh > 0.1 ? std::atan2(-v_c.z(), vh) : 0.0;
    rec.distance = distance;
    rec.p_std = P.template block<3, 3>(kP, kP).diagonal().cwiseSqrt();
    rec.v_std = P.template block<3, 3>(kV, kV).diagonal().cwiseSqrt();
    const Eigen::Matrix3d Pphi = P.template block<3, 3>(kPhi, kPhi);
    rec.roll_std = std::sqrt(std::max(0.0, ax.x.dot(Pphi * ax.x)));
    rec.heading_std = std::sqrt(std::max(0.0, down.dot(Pphi * down)));
    rec.p_cov_ne = P.template block<2, 2>(kP, kP);
    if constexpr (kRadius) {
      rec.wheel_radius_scale = radius_scale;
      rec.wheel_radius_scale_std = std::sqrt(std::max(0.0, P(kK, kK)));
    }
    result.navigation.push_back(rec);
  };

  record(0, Correct(s[0], x).gyro, true);
  // The static start is the alignment's: its mean rate is the gyro bias and its mean specific
  // force the tilt, so the aligned state and its covariance describe the end of the static
  // samples, and the filter starts there. Propagating through those samples again used them
  // twice: the heading error over them is exactly zero (the rates minus their own mean integrate
  // to zero), while the filter added ARW^2 T + (ARW^2 / T) T^2 = 2 ARW^2 T to the heading
  // variance (0.018 deg after 10 s of 0.24 deg/sqrt(h), against 0.02-0.03 deg after a 700 m lap
  // of the simulated drives: the heading NEES was 0.84 of 1).
  const size_t first_step = std::max<size_t>(1, summary.alignment.static_samples);
  for (size_t k = 1; k < first_step; ++k) record(k, Correct(s[k], x).gyro, true);
  x.time = s[first_step - 1].time;
  for (size_t k = first_step; k < n; ++k) {
    const double dt = s[k].time - s[k - 1].time;
    const Corrected c = Correct(s[k], x);
    Increment cur{c.gyro * dt, c.accel * dt, dt};
    // The error dynamics over the interval see the attitude at its middle: the sensor turns by
    // omega dt during it (0.07 rad at 14 rad/s, 200 Hz), and with the start-of-interval
    // attitude C f_b carries a spurious horizontal g omega dt / 2 (0.35 m/s^2 at 14 rad/s,
    // along the vehicle's x, steady while the wheel spins) through which the filter "observed"
    // the heading: an initial heading std of 5 deg fell to 0.02 deg in 90 s, the gyro scale
    // factors were estimated against that false heading information (2500 ppm off on robot
    // seed 1) and the heading error reached 8.7 deg while its std said 0.6 deg.
    phi.Step(x.C_bn * ExpSO3(0.5 * cur.dtheta), c.accel, c.gyro, w_ie, dt, tau);
    StrapdownStep(k == first_step ? Increment{} : prev, cur, gravity_n, w_ie, &x);
    prev = cur;

    const bool update = phi.elapsed >= uo.interval_s - 1e-9 &&
                        k + static_cast<size_t>(half_window) < n &&
                        k + 1 >= static_cast<size_t>(half_window);
    Eigen::Vector3d w_now = c.gyro;
    if (update) {
      // Covariance over the interval: P = Phi (P + Q T/2) Phi^T + Q T/2.
      MatrixN Phi = MatrixN::Zero();
      Phi.template block<9, 9>(0, 0) = phi.A;
      Phi.template block<9, 12>(0, 9) = phi.B;
      Phi.template block<12, 12>(9, 9).diagonal().setConstant(phi.d);
      if constexpr (kRadius) Phi(kK, kK) = 1.0;  // a random constant
      const VectorN half_q = 0.5 * phi.elapsed * q;
      P.diagonal() += half_q;
      P = (Phi * P * Phi.transpose()).eval();
      P.diagonal() += half_q;
      phi = Transition();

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
      const Eigen::Vector3d w_mean =
          raw_mean - x.gyro_bias - x.gyro_scale.cwiseProduct(raw_mean);
      w_now = w_c;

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
      const double r_eff = kRadius ? r_wheel * (1.0 + radius_scale) : r_wheel;
      const double spin = g_axle.dot(w_mean);
      const Eigen::Vector3d z(r_eff * spin, 0.0, 0.0);
      const Eigen::Vector3d innovation = z - h;

      Matrix3xN H = Matrix3xN::Zero();
      H.template block<3, 3>(0, kV) = C_nv;
      // Attitude: y = -C a rotates with phi (dy = phi x y); x = unit(y x down) and z = x x y
      // follow; C (w x l) rotates too.
      const Eigen::Vector3d w_raw = ax.y.cross(down);
      const Eigen::Matrix3d Px =
          (Eigen::Matrix3d::Identity() - ax.x * ax.x.transpose()) / w_raw.norm();
      const Eigen::Matrix3d dx_dphi = Px * Skew(down) * Skew(ax.y);  // dx = (..) phi
      const Eigen::Matrix3d dy_dphi = -Skew(ax.y);                   // dy = phi x y
      const Eigen::Matrix3d dz_dphi = -Skew(ax.y) * dx_dphi + Skew(ax.x) * dy_dphi;
      const Eigen::Matrix3d du_dphi = -Skew(u);                      // du = phi x u
      H.template block<1, 3>(0, kPhi) = v_c.transpose() * dx_dphi + ax.x.transpose() * du_dphi;
      H.template block<1, 3>(1, kPhi) = v_c.transpose() * dy_dphi + ax.y.transpose() * du_dphi;
      H.template block<1, 3>(2, kPhi) = v_c.transpose() * dz_dphi + ax.z.transpose() * du_dphi;
      // Gyro errors: w = raw - bg - sg .* raw enters u (du/dbg = C [l x]) and the measured speed.
      const Eigen::Matrix3d du_dbg = C * Skew(lever);
      H.template block<3, 3>(0, kBg) = C_nv * du_dbg;
      H.template block<3, 3>(0, kSg) = C_nv * du_dbg * raw_c.asDiagonal();
      H.template block<1, 3>(0, kBg) += r_eff * g_axle.transpose();
      H.template block<1, 3>(0, kSg) += r_eff * g_axle.cwiseProduct(raw_mean).transpose();
      // The radius scale enters the measured speed only: z = r (1 + k) spin, so H = -r spin.
      // It is told apart from the axle gyro's scale factor (which scales the speed the same
      // way) because that one also turns the wheel angle the INS integrates, which gravity in
      // the rotating accelerometers shows; and the INS's own velocity change (accelerometers
      // whose biases the rotation averages out) is compared with r (1 + k) spin whenever the
      // speed changes.
      if constexpr (kRadius) H(0, kK) = -r_wheel * spin;

      const Eigen::Matrix<double, N, 3> PHt = P * H.transpose();
      const Eigen::Matrix3d S = H * PHt + R;
      const Eigen::Matrix3d S_inv = S.inverse();
      const Eigen::Matrix<double, N, 3> K = PHt * S_inv;
      const VectorN dx = K * innovation;
      nis_sum += innovation.dot(S_inv * innovation);
      const MatrixN IKH = MatrixN::Identity() - K * H;
      P = (IKH * P * IKH.transpose() + K * R * K.transpose()).eval();
      P = (0.5 * (P + P.transpose())).eval();

      x.p += dx.template segment<3>(kP);
      x.v += dx.template segment<3>(kV);
      x.C_bn = ExpSO3(dx.template segment<3>(kPhi)) * x.C_bn;
      x.gyro_bias += dx.template segment<3>(kBg);
      x.accel_bias += dx.template segment<3>(kBa);
      x.gyro_scale += dx.template segment<3>(kSg);
      x.accel_scale += dx.template segment<3>(kSa);
      if constexpr (kRadius) radius_scale += dx(kK);
      ++summary.updates;
    }
    record(k, w_now, update);
  }
  summary.samples = static_cast<long>(n);
  summary.duration_s = s.back().time - s.front().time;
  summary.distance_m = distance;
  summary.mean_nis = summary.updates > 0 ? nis_sum / static_cast<double>(summary.updates) : 0.0;
  summary.final_state = x;
  summary.gyro_scale_std = P.template block<3, 3>(kSg, kSg).diagonal().cwiseSqrt();
  if constexpr (kRadius) {
    summary.wheel_radius_scale = radius_scale;
    summary.wheel_radius_scale_std = std::sqrt(std::max(0.0, P(kK, kK)));
  }
  return result;
}

InsResult RunFilter(const ImuData& data, const InsOptions& options) {
  return options.mounting.wheel_radius_scale_std > 0.0 ? RunFilterN<22>(data, options)
                                                       : RunFilterN<21>(data, options);
}
}  // namespace

}  // namespace wheelslam::ins
