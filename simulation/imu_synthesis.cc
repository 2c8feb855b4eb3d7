#include "simulation/imu_synthesis.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

#include "common/angles.h"
#include "common/error.h"
#include "common/random.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "simulation/speed_profile.h"
#include "simulation/terrain.h"

namespace wheelslam::simulation {
namespace {

// Streams of the IMU error draws (combined with the simulation seed; the simulator's own streams
// are below 40).
enum Stream : uint64_t {
  kGyroNoise = 40,
  kAccelNoise = 41,
  kGyroBias = 42,
  kAccelBias = 43,
  kScale = 44,
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Eigen::Matrix3d Rot(int axis, double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// The rotation that takes the sensor's axle axis to the wheel frame's left (-y).
Eigen::Matrix3d SensorToWheel(const Eigen::Vector3d& axle) {
  const Eigen::Vector3d target(0.0, -1.0, 0.0);
  const Eigen::Vector3d k = axle.cross(target);
  const double c = axle.dot(target);
  if (k.norm() < 1e-12) return c > 0.0 ? Eigen::Matrix3d::Identity() : Rot(0, common::kPi);
  return Eigen::AngleAxisd(std::atan2(k.norm(), c), k.normalized()).toRotationMatrix();
}

// Arc length s(t) of the route timing: constant acceleration between route samples (the speed
// profile's model), dwell at stops. Queried with non-decreasing t.
class ArcLengthClock {
 public:
  ArcLengthClock(const Route& route, const RouteTiming& timing) : route_(route), timing_(timing) {}
  // s and speed at time t.
  void At(double t, double* s, double* v) {
    const std::vector<PathSample>& p = route_.samples;
    const size_t n = p.size();
    if (t <= timing_.arrive_s.front()) {
      *s = 0.0;
      *v = 0.0;
      return;
    }
    while (j_ + 1 < n && t >= timing_.arrive_s[j_ + 1]) ++j_;
    if (j_ + 1 >= n) {
      *s = p.back().s;
      *v = 0.0;
      return;
    }
    if (t <= timing_.depart_s[j_]) {
      *s = p[j_].s;
      *v = 0.0;  // dwelling (a stop's speed is zero)
      return;
    }
    const double D = timing_.arrive_s[j_ + 1] - timing_.depart_s[j_];
    const double tau = t - timing_.depart_s[j_];
    const double v0 = timing_.speed_mps[j_], v1 = timing_.speed_mps[j_ + 1];
    const double ds = p[j_ + 1].s - p[j_].s;
    // ds = (v0 + v1) D / 2 in the profile; rescale so the segment ends exactly at ds.
    const double k = (v0 + v1) > 0.0 ? 2.0 * ds / ((v0 + v1) * D) : 1.0;
    *s = p[j_].s + k * (v0 * tau + 0.5 * (v1 - v0) / D * tau * tau);
    *v = k * (v0 + (v1 - v0) * tau / D);
  }

 private:
  const Route& route_;
  const RouteTiming& timing_;
  size_t j_ = 0;
};

// Heading (continuous) at arc length s, linear between route samples. Non-decreasing queries.
class HeadingAlong {
 public:
  explicit HeadingAlong(const Route& route) : p_(route.samples) {}
  double At(double s) {
    while (j_ + 2 < p_.size() && s >= p_[j_ + 1].s) ++j_;
    while (j_ > 0 && s < p_[j_].s) --j_;
    const double f = std::clamp((s - p_[j_].s) / (p_[j_ + 1].s - p_[j_].s), 0.0, 1.0);
    return p_[j_].heading + f * (p_[j_ + 1].heading - p_[j_].heading);
  }

 private:
  const std::vector<PathSample>& p_;
  size_t j_ = 0;
};

}  // namespace

void ImuSynthesisOptions::Validate() const {
  const auto check = [](bool ok, const std::string& key, const std::string& rule) {
    if (!ok) throw common::ConfigError("key imu." + key + ": " + rule);
  };
  check(rate_hz >= 50.0 && rate_hz <= 2000.0, "rate_hz", "must be in [50, 2000]");
  check(substeps >= 1 && substeps <= 64, "substeps", "must be in 1..64");
  check(static_start_s >= 0.0 && static_start_s <= 600.0, "static_start_s", "must be in [0, 600]");
  check(static_end_s >= 0.0 && static_end_s <= 600.0, "static_end_s", "must be in [0, 600]");
  check(std::abs(axle_axis.norm() - 1.0) < 1e-9, "axle_axis", "must be a unit sensor axis");
  check(lever_arm_m.cwiseAbs().maxCoeff() <= 0.5, "lever_arm_m", "each |component| <= 0.5 m");
  check(std::isfinite(initial_wheel_angle_deg), "initial_wheel_angle_deg", "must be finite");
  check(gravity_mps2 >= 9.7 && gravity_mps2 <= 9.9, "gravity_mps2", "must be in [9.7, 9.9]");
  check(gyro_arw_deg_per_sqrt_h >= 0.0, "gyro_arw_deg_per_sqrt_h", "must be >= 0");
  check(accel_vrw_mps_per_sqrt_h >= 0.0, "accel_vrw_mps_per_sqrt_h", "must be >= 0");
  check(gyro_bias_deg_per_h >= 0.0, "gyro_bias_deg_per_h", "must be >= 0");
  check(accel_bias_mgal >= 0.0, "accel_bias_mgal", "must be >= 0");
  check(gyro_scale_ppm >= 0.0, "gyro_scale_ppm", "must be >= 0");
  check(accel_scale_ppm >= 0.0, "accel_scale_ppm", "must be >= 0");
  check(correlation_time_h > 0.0, "correlation_time_h", "must be > 0");
}

ImuSynthesisResult SynthesizeImu(const Scenario& sc, const ImuSynthesisOptions& o,
                                 int truth_every) {
  sc.Validate();
  o.Validate();
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& road : sc.roads) roads.emplace_back(road);
  const Route route = BuildRoute(sc, roads, sc.seed);
  const RouteTiming timing = TimeRoute(route, sc.vehicle, sc.start_time_s, sc.seed);
  const Terrain terrain(sc, roads, TerrainSeed(sc));

  // The bank along the route every 0.25 m (linear in between).
  constexpr double kBankStep = 0.25;
  const double length = route.length_m();
  std::vector<double> bank_grid(static_cast<size_t>(std::ceil(length / kBankStep)) + 2);
  {
    const std::vector<PathSample>& p = route.samples;
    size_t j = 0;
    for (size_t i = 0; i < bank_grid.size(); ++i) {
      const double s = std::min(length, i * kBankStep);
      while (j + 2 < p.size() && s >= p[j + 1].s) ++j;
      const PathSample& a = p[j];
      const PathSample& b = p[j + 1];
      const double f = std::clamp((s - a.s) / (b.s - a.s), 0.0, 1.0);
      PathSample q = f < 0.5 ? a : b;
      q.position = a.position + f * (b.position - a.position);
      q.heading = a.heading + f * (b.heading - a.heading);
      if (a.piece == b.piece) {
        q.station = a.station + f * (b.station - a.station);
        q.lateral = a.lateral + f * (b.lateral - a.lateral);
        if (std::abs(b.station - a.station) > 1.0) q.station = f < 0.5 ? a.station : b.station;
      }
      bank_grid[i] = terrain.Roll(route, q);
    }
  }
  const auto bank_at = [&](double s) {
    const double x = std::clamp(s, 0.0, length) / kBankStep;
    const size_t i = std::min(static_cast<size_t>(x), bank_grid.size() - 2);
    const double f = x - static_cast<double>(i);
    return bank_grid[i] + f * (bank_grid[i + 1] - bank_grid[i]);
  };

  const double T = 1.0 / o.rate_hz;
  const int M = o.substeps;
  const double h = T / M;
  const double t_begin = timing.arrive_s.front() - o.static_start_s;
  const double t_end = timing.arrive_s.back() + o.static_end_s;
  const long samples = static_cast<long>(std::ceil((t_end - t_begin) / T));
  const double r = sc.vehicle.wheel_radius_m;
  const double theta0 = common::DegToRad(o.initial_wheel_angle_deg);
  const Eigen::Matrix3d C_wb = SensorToWheel(o.axle_axis);
  const Eigen::Vector3d g_n(0.0, 0.0, o.gravity_mps2);

  // The fine-grid state: wheel centre, attitude, IMU position.
  struct Point {
    double t = 0.0, s = 0.0, v = 0.0, heading = 0.0, bank = 0.0;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
  };
  ArcLengthClock clock(route, timing);
  HeadingAlong heading_along(route), heading_mid(route);
  const auto make = [&](double t, const Point* previous) {
    Point q;
    q.t = t;
    clock.At(t, &q.s, &q.v);
    q.heading = heading_along.At(q.s);
    q.bank = bank_at(q.s);
    if (previous != nullptr) {
      const double psi = heading_mid.At(0.5 * (previous->s + q.s));
      q.c = previous->c + (q.s - previous->s) * Eigen::Vector2d(std::cos(psi), std::sin(psi));
    }
    // Vehicle FRD roll = -bank (DR convention: left side down positive).
    q.C = Rot(2, q.heading) * Rot(0, -q.bank) * Rot(1, -(theta0 + q.s / r)) * C_wb;
    q.p = Eigen::Vector3d(q.c.x(), q.c.y(), 0.0) - q.C * o.lever_arm_m;
    return q;
  };

  // Sensor errors.
  common::Rng gyro_noise(common::HashCombine(sc.seed, kGyroNoise));
  common::Rng accel_noise(common::HashCombine(sc.seed, kAccelNoise));
  common::Rng gyro_bias_rng(common::HashCombine(sc.seed, kGyroBias));
  common::Rng accel_bias_rng(common::HashCombine(sc.seed, kAccelBias));
  common::Rng scale_rng(common::HashCombine(sc.seed, kScale));
  const double gyro_white = common::DegToRad(o.gyro_arw_deg_per_sqrt_h) / 60.0 / std::sqrt(T);
  const double accel_white = o.accel_vrw_mps_per_sqrt_h / 60.0 / std::sqrt(T);
  const double gyro_bias_std = common::DegToRad(o.gyro_bias_deg_per_h) / 3600.0;
  const double accel_bias_std = o.accel_bias_mgal * 1e-5;
  const double tau = o.correlation_time_h * 3600.0;
  const double decay = std::exp(-T / tau);
  const double drive = std::sqrt(1.0 - decay * decay);
  Eigen::Vector3d bg, ba, sg, sa;
  for (int i = 0; i < 3; ++i) {
    bg[i] = gyro_bias_std * gyro_bias_rng.Normal();
    ba[i] = accel_bias_std * accel_bias_rng.Normal();
    sg[i] = o.gyro_scale_ppm * 1e-6 * scale_rng.Normal();
    sa[i] = o.accel_scale_ppm * 1e-6 * scale_rng.Normal();
  }

  ImuSynthesisResult result;
  result.samples.reserve(samples);
  result.truth.reserve(samples / std::max(1, truth_every) + 2);
  // The wheel centre is integrated from the start; with a frame origin (a drive of a multi-drive
  // world) the truth is in that frame, as the DR rows' truth.
  const Eigen::Vector2d origin = sc.frame_origin
                                     ? Eigen::Vector2d(*sc.frame_origin - route.samples.front().position)
                                     : Eigen::Vector2d::Zero();
  // Window of four grid points j-1, j, j+1, j+2 for the central-difference velocities.
  std::array<Point, 4> w;
  w[1] = make(t_begin, nullptr);
  w[0] = w[1];
  w[0].t -= h;
  w[2] = make(t_begin + h, &w[1]);
  w[3] = make(t_begin + 2.0 * h, &w[2]);
  const auto push_truth = [&](const Point& q) {
    ImuTruth tr;
    tr.time = q.t;
    tr.north = q.c.x() - origin.x();
    tr.east = q.c.y() - origin.y();
    tr.heading = common::WrapAngle(q.heading);
    tr.bank = q.bank;
    tr.distance = q.s;
    tr.speed = q.v;
    result.truth.push_back(tr);
  };
  push_truth(w[1]);
  long grid = 0;
  for (long k = 1; k <= samples; ++k) {
    Eigen::Vector3d dtheta = Eigen::Vector3d::Zero(), dv = Eigen::Vector3d::Zero();
    for (int m = 0; m < M; ++m, ++grid) {
      const Eigen::Vector3d v_j = (w[2].p - w[0].p) / (2.0 * h);
      const Eigen::Vector3d v_j1 = (w[3].p - w[1].p) / (2.0 * h);
      const Eigen::Vector3d f_n = (v_j1 - v_j) / h - g_n;
      const Eigen::AngleAxisd step(w[1].C.transpose() * w[2].C);
      const Eigen::Vector3d rot = step.angle() * step.axis();
      const double a = rot.norm();
      const Eigen::Matrix3d W = Skew(rot / h);
      Eigen::Matrix3d integral;  // of exp(-W tau) over [0, h]
      if (a < 1e-9) {
        integral = h * Eigen::Matrix3d::Identity() - 0.5 * h * h * W;
      } else {
        const double wn2 = (a / h) * (a / h);
        integral = h * Eigen::Matrix3d::Identity() - (1.0 - std::cos(a)) / wn2 * W +
                   (h - std::sin(a) / (a / h)) / wn2 * W * W;
      }
      dtheta += rot;
      dv += integral * (w[1].C.transpose() * f_n);
      // Slide the window.
      w[0] = w[1];
      w[1] = w[2];
      w[2] = w[3];
      w[3] = make(t_begin + static_cast<double>(grid + 3) * h, &w[2]);
    }
    // w[1] is now the grid point at t_begin + k T.
    common::ImuSample sample;
    sample.time = t_begin + static_cast<double>(k) * T;
    Eigen::Vector3d gyro = dtheta / T, accel = dv / T;
    for (int i = 0; i < 3; ++i) {
      bg[i] = decay * bg[i] + drive * gyro_bias_std * gyro_bias_rng.Normal();
      ba[i] = decay * ba[i] + drive * accel_bias_std * accel_bias_rng.Normal();
      gyro[i] = (1.0 + sg[i]) * gyro[i] + bg[i] + gyro_white * gyro_noise.Normal();
      accel[i] = (1.0 + sa[i]) * accel[i] + ba[i] + accel_white * accel_noise.Normal();
    }
    sample.gyro = gyro;
    sample.accel = accel;
    result.samples.push_back(sample);
    if (truth_every > 0 && k % truth_every == 0) push_truth(w[1]);
  }
  return result;
}

}  // namespace wheelslam::simulation
