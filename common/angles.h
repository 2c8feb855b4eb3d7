// Angle helpers: degree/radian conversion and wrapping to (-pi, pi].
#pragma once

#include <cmath>

namespace wheelslam::common {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

constexpr double DegToRad(double deg) { return deg * (kPi / 180.0); }
constexpr double RadToDeg(double rad) { return rad * (180.0 / kPi); }

/// The reference implementation's wrap: one add or subtract of 2 pi. Exact for |a| < 3 pi,
/// which is all the filter ever feeds it (a wrapped heading plus a small increment).
inline double WrapOnce(double a) {
  if (a > kPi) return a - kTwoPi;
  if (a < -kPi) return a + kTwoPi;
  return a;
}

/// Full wrap to [-pi, pi] for any finite angle.
inline double WrapAngle(double a) {
  if (a >= -kPi && a <= kPi) return a;
  a = std::fmod(a + kPi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - kPi;
}

}  // namespace wheelslam::common
