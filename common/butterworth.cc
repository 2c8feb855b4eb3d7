#include "common/butterworth.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include "common/angles.h"

namespace wheelslam::common {

std::vector<Biquad> ButterworthLowPass(int order, double normalized_cutoff) {
  if (order < 2 || order > 8 || order % 2 != 0) {
    throw std::invalid_argument("Butterworth order must be even, 2..8");
  }
  if (!(normalized_cutoff > 0.0 && normalized_cutoff < 1.0)) {
    throw std::invalid_argument("Butterworth cutoff must be in (0, 1) of Nyquist");
  }
  // Analog prototype poles exp(i pi (2k + n + 1) / (2n)), scaled by the pre-warped cutoff for the
  // bilinear transform z = (2 fs + s) / (2 fs - s) with fs = 2 (SciPy's convention).
  const double fs = 2.0;
  const double warped = 2.0 * fs * std::tan(kPi * normalized_cutoff / fs);
  std::vector<Biquad> sections;
  for (int k = 0; k < order / 2; ++k) {
    const double theta = kPi * (2.0 * k + order + 1.0) / (2.0 * order);
    const std::complex<double> pole =
        warped * std::complex<double>(std::cos(theta), std::sin(theta));
    const std::complex<double> z = (2.0 * fs + pole) / (2.0 * fs - pole);
    Biquad s;
    s.a = {-2.0 * z.real(), std::norm(z)};
    // Zeros at z = -1 (twice); gain for unit DC response: H(1) = 4 g / (1 + a1 + a2).
    const double g = (1.0 + s.a[0] + s.a[1]) / 4.0;
    s.b = {g, 2.0 * g, g};
    sections.push_back(s);
  }
  // SciPy orders the sections with the poles nearest the unit circle last; the product is the
  // same filter either way, and this order is kept fixed for determinism.
  std::reverse(sections.begin(), sections.end());
  return sections;
}

std::vector<double> SosFilter(const std::vector<Biquad>& sos, const std::vector<double>& x,
                              std::vector<double> zi) {
  std::vector<double> y = x;
  for (size_t s = 0; s < sos.size(); ++s) {
    const Biquad& q = sos[s];
    double z1 = zi[2 * s], z2 = zi[2 * s + 1];
    for (double& v : y) {
      const double in = v;
      const double out = q.b[0] * in + z1;
      z1 = q.b[1] * in - q.a[0] * out + z2;
      z2 = q.b[2] * in - q.a[1] * out;
      v = out;
    }
  }
  return y;
}

std::vector<double> SosFilterInitialState(const std::vector<Biquad>& sos) {
  std::vector<double> zi(2 * sos.size());
  double scale = 1.0;
  for (size_t s = 0; s < sos.size(); ++s) {
    const Biquad& q = sos[s];
    const double gain = (q.b[0] + q.b[1] + q.b[2]) / (1.0 + q.a[0] + q.a[1]);
    // Steady state of DF-II-T for a constant input: y = gain, z2 = b2 - a2 y, z1 = b1 - a1 y + z2.
    const double z2 = q.b[2] - q.a[1] * gain;
    const double z1 = q.b[1] - q.a[0] * gain + z2;
    zi[2 * s] = scale * z1;
    zi[2 * s + 1] = scale * z2;
    scale *= gain;
  }
  return zi;
}

std::vector<double> SosFiltFilt(const std::vector<Biquad>& sos, const std::vector<double>& x,
                                int pad) {
  const int n = static_cast<int>(x.size());
  if (pad < 0) pad = 3 * (2 * static_cast<int>(sos.size()) + 1);
  pad = std::min(pad, n - 1);
  if (n < 2 || sos.empty()) return x;
  // Odd extension: 2 x[0] - x[pad..1], x, 2 x[n-1] - x[n-2..n-1-pad].
  std::vector<double> ext;
  ext.reserve(n + 2 * pad);
  for (int i = pad; i >= 1; --i) ext.push_back(2.0 * x[0] - x[i]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (int i = n - 2; i >= n - 1 - pad; --i) ext.push_back(2.0 * x[n - 1] - x[i]);

  const std::vector<double> zi = SosFilterInitialState(sos);
  auto scaled = [&zi](double v) {
    std::vector<double> z = zi;
    for (double& e : z) e *= v;
    return z;
  };
  std::vector<double> y = SosFilter(sos, ext, scaled(ext.front()));
  std::reverse(y.begin(), y.end());
  y = SosFilter(sos, y, scaled(y.front()));
  std::reverse(y.begin(), y.end());
  return std::vector<double>(y.begin() + pad, y.begin() + pad + n);
}

}  // namespace wheelslam::common
