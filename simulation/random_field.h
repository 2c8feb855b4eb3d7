// Seeded random processes for the simulator: Gauss-Markov sequences along distance and random
// Fourier fields (Shinozuka's spectral method: a sum of cosines whose wavenumbers are drawn from
// the field's spectral density, so E[f(x) f(x + d)] is the chosen correlation function exactly).
// Every draw comes from common::Rng, so a seed fixes every value.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/random.h"

namespace wheelslam::simulation {

/// Stable 64-bit hash of a name (FNV-1a), for seeding per-road streams by name.
uint64_t HashName(const std::string& name);

/// First-order Gauss-Markov sequence with stationary std `sigma` and correlation length `length`
/// (correlation exp(-d / length)) at `count` points spaced `step` apart, started in steady state.
std::vector<double> GaussMarkovSequence(common::Rng* rng, int count, double step, double sigma,
                                        double length);

/// Correlation families of the fields.
enum class Correlation {
  kExponential,  ///< exp(-d / L): rough, the roll profiles of real roads
  kGaussian,     ///< exp(-d^2 / (2 L^2)): smooth (differentiable), for paths and speeds
};

/// A stationary zero-mean field on a line with std `sigma` and correlation `kind` of length L;
/// wavelengths below `min_wavelength` are left out (the exponential spectrum is truncated there).
class RandomField1d {
 public:
  RandomField1d() = default;
  RandomField1d(common::Rng* rng, Correlation kind, double sigma, double length,
                double min_wavelength, int modes);
  double Value(double x) const;
  double Derivative(double x) const;

 private:
  std::vector<double> k_, phase_;
  double amplitude_ = 0.0;
};

/// A periodic profile along a road: the harmonics of `period` with wavelengths in
/// [min_wavelength, max_wavelength], with FIXED amplitudes following the exponential correlation
/// exp(-d / L) (its Lorentzian spectrum) and random phases, scaled to std `sigma` exactly. Fixed
/// amplitudes make every realisation's sample statistics over the road equal the model's (random
/// amplitudes would scatter the roll std and autocorrelation of a 700 m road by +-30 %). Tabulated
/// every `grid` metres and interpolated linearly.
class HarmonicProfile {
 public:
  HarmonicProfile() = default;
  HarmonicProfile(common::Rng* rng, double sigma, double length, double min_wavelength,
                  double max_wavelength, double period, double grid = 0.25);
  double Value(double x) const;

 private:
  std::vector<double> table_;
  double period_ = 1.0, grid_ = 0.25;
};

/// A stationary isotropic zero-mean field on the plane whose correlation along any straight line
/// is exp(-d / L) (exponential family), truncated below `min_wavelength`.
class RandomField2d {
 public:
  RandomField2d() = default;
  RandomField2d(common::Rng* rng, double sigma, double length, double min_wavelength, int modes);
  double Value(const Eigen::Vector2d& p) const;

 private:
  std::vector<double> kn_, ke_, phase_;
  double amplitude_ = 0.0;
};

}  // namespace wheelslam::simulation
