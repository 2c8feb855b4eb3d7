// Deterministic random numbers: the same seed gives the same bits on every IEEE-754 platform.
// std::normal_distribution differs between standard libraries, and libm's log is not correctly
// rounded everywhere, so the normal sampler (Marsaglia's polar method) uses a logarithm built
// from exactly-rounded operations only (frexp, +, *, /).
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

/// Sequential generator: SplitMix64 state stepping, 53-bit uniforms, polar-method normals.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  uint64_t NextU64() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return Mix64(state_);
  }
  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

  /// Two independent standard normal draws (Marsaglia polar method).
  void NormalPair(double* z1, double* z2) {
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * PortableLog(s) / s);
    *z1 = u * f;
    *z2 = v * f;
  }
  /// One standard normal draw (the pair's second value is kept for the next call).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double z1;
    NormalPair(&z1, &spare_);
    has_spare_ = true;
    return z1;
  }

 private:
  uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace wheelslam::common
