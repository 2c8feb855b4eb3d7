#include "simulation/random_field.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"

namespace wheelslam::simulation {

uint64_t HashName(const std::string& name) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : name) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::vector<double> GaussMarkovSequence(common::Rng* rng, int count, double step, double sigma,
                                        double length) {
  std::vector<double> x(count > 0 ? count : 0, 0.0);
  if (count <= 0 || sigma == 0.0) return x;
  const double a = std::exp(-step / length);
  const double drive = sigma * std::sqrt(1.0 - a * a);
  x[0] = sigma * rng->Normal();
  for (int i = 1; i < count; ++i) x[i] = a * x[i - 1] + drive * rng->Normal();
  return x;
}

RandomField1d::RandomField1d(common::Rng* rng, Correlation kind, double sigma, double length,
                             double min_wavelength, int modes) {
  amplitude_ = sigma * std::sqrt(2.0 / modes);
  const double k_max = common::kTwoPi / min_wavelength;
  k_.resize(modes);
  phase_.resize(modes);
  for (int m = 0; m < modes; ++m) {
    double k;
    if (kind == Correlation::kExponential) {
      // The spectrum of exp(-|d|/L) is Cauchy: |k| = tan(pi u / 2) / L, truncated at k_max.
      const double u_max = 2.0 / common::kPi * std::atan(length * k_max);
      k = std::tan(0.5 * common::kPi * u_max * rng->Uniform()) / length;
    } else {
      k = rng->Normal() / length;  // spectrum of exp(-d^2 / 2L^2) is N(0, 1/L^2)
    }
    k_[m] = k;
    phase_[m] = common::kTwoPi * rng->Uniform();
  }
}

double RandomField1d::Value(double x) const {
  double sum = 0.0;
  for (size_t m = 0; m < k_.size(); ++m) sum += std::cos(k_[m] * x + phase_[m]);
  return amplitude_ * sum;
}

double RandomField1d::Derivative(double x) const {
  double sum = 0.0;
  for (size_t m = 0; m < k_.size(); ++m) sum -= k_[m] * std::sin(k_[m] * x + phase_[m]);
  return amplitude_ * sum;
}

HarmonicProfile::HarmonicProfile(common::Rng* rng, double sigma, double length,
                                 double min_wavelength, double max_wavelength, double period,
                                 double grid)
    : period_(period) {
  const int points = std::max(2, static_cast<int>(std::ceil(period / grid)));
  grid_ = period / points;
  table_.assign(points + 1, 0.0);
  const int harmonics = std::max(1, static_cast<int>(std::floor(period / min_wavelength)));
  const int first =
      std::min(harmonics, std::max(1, static_cast<int>(std::ceil(period / max_wavelength))));
  std::vector<double> amplitude(harmonics, 0.0), phase(harmonics);
  double total = 0.0;
  for (int j = 0; j < harmonics; ++j) {
    const double k = common::kTwoPi * (j + 1) / period;
    // Variance share ~ spectral density; none beyond max_wavelength (the lowest harmonics).
    amplitude[j] = j + 1 < first ? 0.0 : 1.0 / (1.0 + length * length * k * k);
    total += amplitude[j];
    phase[j] = common::kTwoPi * rng->Uniform();
  }
  std::vector<double> a_cos(harmonics), a_sin(harmonics);
  for (int j = 0; j < harmonics; ++j) {
    const double a = sigma * std::sqrt(2.0 * amplitude[j] / total);  // var = a^2 / 2 per cosine
    a_cos[j] = a * std::cos(phase[j]);
    a_sin[j] = a * std::sin(phase[j]);
  }
  // sum_j a_j cos((j+1) theta + phase_j), with e^(i (j+1) theta) by repeated rotation.
  for (int i = 0; i <= points; ++i) {
    const double theta = common::kTwoPi * i / points;
    const double c = std::cos(theta), s = std::sin(theta);
    double re = c, im = s, sum = 0.0;
    for (int j = 0; j < harmonics; ++j) {
      sum += a_cos[j] * re - a_sin[j] * im;
      const double next_re = re * c - im * s;
      im = re * s + im * c;
      re = next_re;
    }
    table_[i] = sum;
  }
}

double HarmonicProfile::Value(double x) const {
  if (table_.empty()) return 0.0;
  double u = std::fmod(x, period_);
  if (u < 0.0) u += period_;
  const double f = u / grid_;
  const int i = std::min(static_cast<int>(f), static_cast<int>(table_.size()) - 2);
  const double w = f - i;
  return (1.0 - w) * table_[i] + w * table_[i + 1];
}

RandomField2d::RandomField2d(common::Rng* rng, double sigma, double length, double min_wavelength,
                             int modes) {
  amplitude_ = sigma * std::sqrt(2.0 / modes);
  // The 2-D spectral density of exp(-r/L) is proportional to (1 + L^2 k^2)^(-3/2); its radial
  // distribution has CDF F(k) = 1 - (1 + L^2 k^2)^(-1/2), inverted here and truncated at k_max.
  const double k_max = common::kTwoPi / min_wavelength;
  const double f_max = 1.0 - 1.0 / std::sqrt(1.0 + length * length * k_max * k_max);
  kn_.resize(modes);
  ke_.resize(modes);
  phase_.resize(modes);
  for (int m = 0; m < modes; ++m) {
    const double one_minus_u = 1.0 - f_max * rng->Uniform();
    const double k = std::sqrt(1.0 / (one_minus_u * one_minus_u) - 1.0) / length;
    const double direction = common::kTwoPi * rng->Uniform();
    kn_[m] = k * std::cos(direction);
    ke_[m] = k * std::sin(direction);
    phase_[m] = common::kTwoPi * rng->Uniform();
  }
}

double RandomField2d::Value(const Eigen::Vector2d& p) const {
  double sum = 0.0;
  for (size_t m = 0; m < kn_.size(); ++m)
    sum += std::cos(kn_[m] * p.x() + ke_[m] * p.y() + phase_[m]);
  return amplitude_ * sum;
}

}  // namespace wheelslam::simulation
