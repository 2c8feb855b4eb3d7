// The roll low-pass against SciPy: scipy.signal.butter(4, 0.04, output='sos') and sosfiltfilt.
#include "simulation/butterworth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace wheelslam::simulation {
namespace {

TEST(ButterworthTest, SectionsMatchScipy) {
  const std::vector<Biquad> sos = ButterworthLowPass(4, 0.04);
  ASSERT_EQ(sos.size(), 2u);
  // Denominators from SciPy 1.10 (same section order); numerators differ only in how the gain
  // is spread, so compare their product and the overall DC gain.
  EXPECT_NEAR(sos[0].a[0], -1.77831349, 1e-8);
  EXPECT_NEAR(sos[0].a[1], 0.792447472, 1e-8);
  EXPECT_NEAR(sos[1].a[0], -1.89341560, 1e-8);
  EXPECT_NEAR(sos[1].a[1], 0.908464413, 1e-8);
  EXPECT_NEAR(sos[0].b[0] * sos[1].b[0], 1.32937289e-05, 1e-13);
  for (const Biquad& q : sos) {
    EXPECT_NEAR((q.b[0] + q.b[1] + q.b[2]) / (1.0 + q.a[0] + q.a[1]), 1.0, 1e-12);
  }
}

TEST(ButterworthTest, FiltFiltMatchesScipy) {
  std::vector<double> x(300);
  for (int i = 0; i < 300; ++i)
    x[i] = std::sin(0.05 * i) + 0.3 * std::cos(0.9 * i) + 0.001 * i * i / 300.0;
  const std::vector<double> y = SosFiltFilt(ButterworthLowPass(4, 0.04), x);
  // scipy.signal.sosfiltfilt(scipy.signal.butter(4, 0.04, output='sos'), x) at these indices.
  const std::vector<std::pair<int, double>> expected = {
      {0, 0.27166046859687293},   {1, 0.2984031306696857},   {10, 0.5493365241695739},
      {100, -0.9243752496900547}, {150, 1.0125031646205205}, {298, 1.2275392051731147},
      {299, 1.2263528772743273}};
  for (const auto& [i, value] : expected) EXPECT_NEAR(y[i], value, 1e-12) << "index " << i;
}

TEST(ButterworthTest, ZeroPhaseAndUnitDcGain) {
  const std::vector<Biquad> sos = ButterworthLowPass(4, 0.04);
  std::vector<double> constant(500, -0.028);
  for (double v : SosFiltFilt(sos, constant)) EXPECT_NEAR(v, -0.028, 1e-12);
  // A wave well below the cutoff passes without delay: its peaks stay where they were.
  std::vector<double> wave(2000);
  for (int i = 0; i < 2000; ++i) wave[i] = std::cos(2.0 * 3.14159265358979 * i / 400.0);
  const std::vector<double> y = SosFiltFilt(sos, wave);
  EXPECT_NEAR(y[800], 1.0, 1e-3);
  EXPECT_GT(y[800], y[799]);
  EXPECT_GT(y[800], y[801]);
  // And a wave far above it is removed.
  std::vector<double> fast(2000);
  for (int i = 0; i < 2000; ++i) fast[i] = std::cos(2.0 * 3.14159265358979 * i / 5.0);
  const std::vector<double> z = SosFiltFilt(sos, fast);
  for (int i = 200; i < 1800; ++i) ASSERT_LT(std::abs(z[i]), 1e-4);
}

TEST(ButterworthTest, RejectsBadDesigns) {
  EXPECT_THROW(ButterworthLowPass(3, 0.04), std::invalid_argument);
  EXPECT_THROW(ButterworthLowPass(4, 0.0), std::invalid_argument);
  EXPECT_THROW(ButterworthLowPass(4, 1.0), std::invalid_argument);
  EXPECT_THROW(ButterworthLowPass(10, 0.2), std::invalid_argument);
}

}  // namespace
}  // namespace wheelslam::simulation
