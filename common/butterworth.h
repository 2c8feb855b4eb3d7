// Digital Butterworth low-pass as second-order sections, and zero-phase (forward-backward)
// filtering: the low-pass Wheel-INS applied to the roll of the real file. Design and filtering
// follow scipy.signal.butter(..., output='sos') and sosfiltfilt (odd extension at both ends,
// steady-state initial conditions), so results can be checked against SciPy.
#pragma once

#include <array>
#include <vector>

namespace wheelslam::common {

/// One biquad: b0 b1 b2 / 1 a1 a2 (a0 = 1).
struct Biquad {
  std::array<double, 3> b{};
  std::array<double, 2> a{};
};

/// Low-pass Butterworth of even `order` (2..8) with cutoff `normalized_cutoff` in (0, 1) as a
/// fraction of the Nyquist frequency (SciPy's Wn); unit gain at DC. Bilinear transform with
/// pre-warping. Throws std::invalid_argument on bad arguments.
std::vector<Biquad> ButterworthLowPass(int order, double normalized_cutoff);

/// Runs the sections forward over x (direct form II transposed) from state `zi` (2 per section).
std::vector<double> SosFilter(const std::vector<Biquad>& sos, const std::vector<double>& x,
                              std::vector<double> zi);

/// Steady-state state of the sections for a unit step input (SciPy's sosfilt_zi).
std::vector<double> SosFilterInitialState(const std::vector<Biquad>& sos);

/// Zero-phase filtering: forward then backward, with odd extension of `pad` samples at each end
/// (-1 = SciPy's default 3 (2 sections + 1), limited to x.size() - 1). Returns x when too short.
std::vector<double> SosFiltFilt(const std::vector<Biquad>& sos, const std::vector<double>& x,
                                int pad = -1);

}  // namespace wheelslam::common
