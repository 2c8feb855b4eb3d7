#include "ins/strapdown.h"

#include <cmath>

#include <Eigen/Geometry>

namespace wheelslam::ins {

Eigen::Matrix3d Skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  const Eigen::Matrix3d S = Skew(phi);
  double s, c;
  if (a2 < 1e-12) {
    s = 1.0 - a2 / 6.0;
    c = 0.5 - a2 / 24.0;
  } else {
    const double a = std::sqrt(a2);
    s = std::sin(a) / a;
    c = (1.0 - std::cos(a)) / a2;
  }
  return Eigen::Matrix3d::Identity() + s * S + c * S * S;
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

void StrapdownStep(const Increment& prev, const Increment& cur, const Eigen::Vector3d& gravity_n,
                   const Eigen::Vector3d& w_ie_n, NavState* state) {
  const double dt = cur.dt;
  const Eigen::Vector3d& a = cur.dtheta;
  const Eigen::Vector3d phi = a + prev.dtheta.cross(a) / 12.0;
  const double t2 = phi.squaredNorm();
  double c1, c2;  // (1 - cos t)/t^2 and (1 - sin t / t)/t^2
  if (t2 < 1e-8) {
    c1 = 0.5 - t2 / 24.0;
    c2 = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    c1 = (1.0 - std::cos(t)) / t2;
    c2 = (1.0 - std::sin(t) / t) / t2;
  }
  const Eigen::Vector3d pxv = phi.cross(cur.dv);
  const Eigen::Vector3d dv_b = cur.dv + c1 * pxv + c2 * phi.cross(pxv) +
                               (prev.dtheta.cross(cur.dv) + prev.dv.cross(a)) / 12.0;
  const Eigen::Matrix3d C0 = state->C_bn;
  Eigen::Vector3d dv_n = C0 * dv_b;
  const bool earth = w_ie_n.squaredNorm() > 0.0;
  if (earth) {
    // Half the frame rotation over the interval applied to the transformed increment.
    dv_n -= 0.5 * (w_ie_n * dt).cross(dv_n);
    dv_n -= 2.0 * w_ie_n.cross(state->v) * dt;  // Coriolis
  }
  dv_n += gravity_n * dt;
  const Eigen::Vector3d v0 = state->v;
  state->v = v0 + dv_n;
  state->p += 0.5 * (v0 + state->v) * dt;
  Eigen::Matrix3d C1 = C0 * ExpSO3(phi);
  if (earth) C1 = ExpSO3(-w_ie_n * dt) * C1;
  state->C_bn = C1;
  state->time += dt;
}

}  // namespace wheelslam::ins
