// Deterministic random numbers: the same seed gives the same bits on every IEEE-754 platform.
// std::normal_distribution differs between standard libraries, and libm's log is not correctly
// rounded everywhere, so the normal sampler (the ziggurat) builds its tables and its rare wedge
// and tail branches on exp and log made of exactly-rounded operations only (frexp, ldexp, +, *, /).
#pragma once

#include <cmath>
#include <cstdint>

namespace wheelslam::common {

/// SplitMix64 finaliser (Steele et al. 2014): a bijective 64-bit mix.
inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Combines a seed with stream identifiers into a well-mixed 64-bit state.
inline uint64_t HashCombine(uint64_t seed, uint64_t a, uint64_t b = 0) {
  uint64_t h = Mix64(seed + 0x9e3779b97f4a7c15ULL);
  h = Mix64(h ^ (a + 0x632be59bd9b4e019ULL));
  return Mix64(h ^ (b + 0x85157af5ULL));
}

/// Natural logarithm for x > 0 from exactly-rounded operations (about 1 ulp accurate).
inline double PortableLog(double x) {
  int exponent = 0;
  double m = std::frexp(x, &exponent);  // x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    --exponent;
  }
  // log(m) = 2 atanh(z), z = (m - 1) / (m + 1), |z| <= 0.1716: series to z^25.
  const double z = (m - 1.0) / (m + 1.0);
  const double z2 = z * z;
  double series = 1.0 / 25.0;
  for (int k = 23; k >= 1; k -= 2) series = series * z2 + 1.0 / k;
  const double log_m = 2.0 * z * series;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // high bits of ln 2 (exact * e)
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  return exponent * kLn2Hi + (log_m + exponent * kLn2Lo);
}

/// exp(x) from exactly-rounded operations (about 1 ulp accurate for |x| < 700).
inline double PortableExp(double x) {
  if (x < -745.0) return 0.0;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double k = std::nearbyint(x * 1.44269504088896338700);  // x / ln 2, rounded to even
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;                // |r| <= 0.35
  double series = 1.0;
  for (int n = 16; n >= 1; --n) series = 1.0 + series * r / n;
  return std::ldexp(series, static_cast<int>(k));
}

namespace internal {
/// Ziggurat tables (Marsaglia and Tsang 2000, in Doornik's 2005 ZIGNOR layout): 128 layers.
struct ZigguratTables {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;          // start of the tail
  static constexpr double kV = 9.91256303526217e-3;     // area of each layer
  double x[kLayers + 1];
  double ratio[kLayers];
  ZigguratTables() {
    double f = PortableExp(-0.5 * kR * kR);
    x[0] = kV / f;  // the bottom layer's pseudo-width: V / f(R)
    x[1] = kR;
    x[kLayers] = 0.0;
    for (int i = 2; i < kLayers; ++i) {
      x[i] = std::sqrt(-2.0 * PortableLog(kV / x[i - 1] + f));
      f = PortableExp(-0.5 * x[i] * x[i]);
    }
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};
inline const ZigguratTables& Ziggurat() {
  static const ZigguratTables tables;
  return tables;
}
}  // namespace internal

/// Sequential generator: SplitMix64 state stepping, 53-bit uniforms, ziggurat normals.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  uint64_t NextU64() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return Mix64(state_);
  }
  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

  /// A standard normal draw: the ziggurat method (layer from the low 7 bits, position from the
  /// high 53 bits of one 64-bit draw; about 1 % of draws take the wedge or tail branch, kept out
  /// of line so that the common case is a handful of instructions).
  double Normal() {
    const internal::ZigguratTables& z = internal::Ziggurat();
    const uint64_t bits = NextU64();
    const int i = static_cast<int>(bits & 0x7F);
    const double u = 2.0 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1.0;  // [-1, 1)
    if (std::abs(u) < z.ratio[i]) return u * z.x[i];
    return NormalBeyondRectangle(i, u);
  }
  /// Two independent standard normal draws.
  void NormalPair(double* z1, double* z2) {
    *z1 = Normal();
    *z2 = Normal();
  }

 private:
  // The rest of the ziggurat loop for a draw (i, u) outside its layer's rectangle: the tail for
  // the bottom layer, the wedge test otherwise, and fresh draws until one is accepted.
  __attribute__((noinline)) double NormalBeyondRectangle(int i, double u) {
    const internal::ZigguratTables& z = internal::Ziggurat();
    for (;;) {
      if (i == 0) return Tail(internal::ZigguratTables::kR, u < 0.0);
      const double x = u * z.x[i];
      const double f0 = PortableExp(-0.5 * (z.x[i] * z.x[i] - x * x));
      const double f1 = PortableExp(-0.5 * (z.x[i + 1] * z.x[i + 1] - x * x));
      if (f1 + Uniform() * (f0 - f1) < 1.0) return x;
      const uint64_t bits = NextU64();
      i = static_cast<int>(bits & 0x7F);
      u = 2.0 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1.0;
      if (std::abs(u) < z.ratio[i]) return u * z.x[i];
    }
  }

  // Marsaglia's tail method beyond r.
  double Tail(double r, bool negative) {
    double x, y;
    do {
      x = PortableLog(1.0 - Uniform()) / r;  // 1 - U in (0, 1]: log is finite
      y = PortableLog(1.0 - Uniform());
    } while (-2.0 * y < x * x);
    return negative ? x - r : r - x;
  }

  uint64_t state_;
};

}  // namespace wheelslam::common
