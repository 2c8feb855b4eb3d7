// sin and cos from exactly-rounded operations (fdlibm's kernels after a Cody-Waite reduction), so
// trajectories are the same bits on every IEEE-754 platform and libm version. Accurate to about
// 1 ulp for |x| <= 8 (the filter feeds it wrapped headings); larger arguments fall back to libm.
#pragma once

#include <cmath>

namespace wheelslam::common {

namespace internal {
// fdlibm k_sin.c / k_cos.c minimax coefficients on [-pi/4, pi/4].
inline double KernelSin(double x) {
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double z = x * x;
  const double w = z * z;
  const double r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
  const double v = z * x;
  return x + v * (S1 + z * r);
}
inline double KernelCos(double x) {
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = x * x;
  const double w = z * z;
  const double r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
  const double hz = 0.5 * z;
  const double one_minus_hz = 1.0 - hz;
  return one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * r);
}
}  // namespace internal

/// *s = sin(x), *c = cos(x).
inline void PortableSinCos(double x, double* s, double* c) {
  if (!(std::abs(x) <= 8.0)) {  // not needed by the filter; keep it correct anyway
    *s = std::sin(x);
    *c = std::cos(x);
    return;
  }
  // x = n pi/2 + y, |y| <= pi/4 (+ a hair); pi/2 in three parts (fdlibm's pio2_1, pio2_2, ...).
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double kPio2_2 = 6.07710050630396597660e-11;   // next 33 bits
  constexpr double kPio2_2t = 2.02226624879595063154e-21;  // pi/2 - (pio2_1 + pio2_2)
  const double n = std::nearbyint(x * kTwoOverPi);
  const double y = ((x - n * kPio2_1) - n * kPio2_2) - n * kPio2_2t;
  const double sy = internal::KernelSin(y), cy = internal::KernelCos(y);
  switch (static_cast<int>(n) & 3) {
    case 0: *s = sy; *c = cy; break;
    case 1: *s = cy; *c = -sy; break;
    case 2: *s = -sy; *c = -cy; break;
    default: *s = -cy; *c = sy; break;
  }
}

}  // namespace wheelslam::common
