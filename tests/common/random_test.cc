// The portable generator: exp/log accuracy, and the ziggurat's normal distribution.
#include "common/random.h"

#include "common/portable_math.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace wheelslam::common {
namespace {

TEST(RandomTest, PortableLogMatchesLibm) {
  Rng rng(3);
  for (int i = 0; i < 10000; ++i) {
    const double x = std::ldexp(rng.Uniform() + 0.5, static_cast<int>(rng.NextU64() % 60) - 50);
    EXPECT_NEAR(PortableLog(x), std::log(x), 4e-16 * std::max(1.0, std::abs(std::log(x))));
  }
}

TEST(RandomTest, PortableExpMatchesLibm) {
  Rng rng(5);
  for (int i = 0; i < 10000; ++i) {
    const double x = (rng.Uniform() - 0.7) * 100.0;
    EXPECT_NEAR(PortableExp(x) / std::exp(x), 1.0, 1e-15) << x;
  }
  EXPECT_EQ(PortableExp(0.0), 1.0);
  EXPECT_EQ(PortableExp(-800.0), 0.0);
}

TEST(RandomTest, NormalMomentsAndSeedDependence) {
  Rng rng(42);
  double sum = 0, sum2 = 0, sum4 = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal();
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.006);
  EXPECT_NEAR(sum2 / n, 1.0, 0.008);
  EXPECT_NEAR(sum4 / n, 3.0, 0.05);
  Rng a(1), b(1), c(2);
  const double za = a.Normal(), zb = b.Normal(), zc = c.Normal();
  EXPECT_EQ(za, zb);
  EXPECT_NE(za, zc);
}

// Histogram of 10^6 draws against the normal CDF, including the ziggurat's tail (|z| > 3.44).
TEST(RandomTest, NormalHistogramMatchesCdf) {
  Rng rng(2024);
  const std::vector<double> edges = {-4.0, -3.44, -3.0, -2.0, -1.0, -0.5, 0.0,
                                     0.5,  1.0,   2.0,  3.0,  3.44, 4.0};
  std::vector<int> counts(edges.size() + 1, 0);
  const int n = 1000000;
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal();
    size_t bin = 0;
    while (bin < edges.size() && z >= edges[bin]) ++bin;
    ++counts[bin];
  }
  auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double chi2 = 0.0;
  for (size_t bin = 0; bin <= edges.size(); ++bin) {
    const double lo = bin == 0 ? 0.0 : cdf(edges[bin - 1]);
    const double hi = bin == edges.size() ? 1.0 : cdf(edges[bin]);
    const double expected = n * (hi - lo);
    chi2 += (counts[bin] - expected) * (counts[bin] - expected) / expected;
  }
  // 12 degrees of freedom: the 99.9 % quantile is 32.9.
  EXPECT_LT(chi2, 32.9);
}

TEST(PortableMathTest, SinCosWithinTwoUlpOfLibm) {
  Rng rng(9);
  for (int i = 0; i < 200000; ++i) {
    const double x = (rng.Uniform() - 0.5) * 16.0;
    double s, c;
    PortableSinCos(x, &s, &c);
    EXPECT_NEAR(s, std::sin(x), 2.3e-16) << x;
    EXPECT_NEAR(c, std::cos(x), 2.3e-16) << x;
  }
  double s, c;
  PortableSinCos(0.0, &s, &c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  PortableSinCos(100.0, &s, &c);  // outside the reduced range: libm
  EXPECT_EQ(s, std::sin(100.0));
}

}  // namespace
}  // namespace wheelslam::common
