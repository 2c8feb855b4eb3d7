// The pose-graph residual: hand-computed values, whitening by the upper Cholesky factor for a
// non-diagonal information, analytic Jacobians against numeric differentiation, and the angle
// manifold's identities near +-pi.
#include <ceres/gradient_checker.h>
#include <ceres/manifold_test_utils.h>
#include <ceres/numeric_diff_cost_function.h>
#include <ceres/product_manifold.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backend/angle_manifold.h"
#include "backend/relative_pose_cost.h"
#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::backend {
namespace {

using common::kPi;

Eigen::Matrix3d RandomInformation(common::Rng& rng) {
  Eigen::Matrix3d a;
  for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = rng.Uniform() - 0.5;
  return a * a.transpose() * 50.0 + Eigen::Matrix3d::Identity();  // SPD, non-diagonal
}

TEST(RelativePoseCostTest, HandComputedResidual) {
  // Node a at (1, 2) facing east (90 deg); b 3 m further east and turned by 10 deg.
  const double xa[3] = {1.0, 2.0, kPi / 2};
  const double xb[3] = {1.0, 5.0, kPi / 2 + common::DegToRad(10.0)};
  const common::Pose2 z{3.0, 0.0, common::DegToRad(10.0)};
  Eigen::Vector3d e = RelativePoseCost::Error(xa, xb, z);
  EXPECT_NEAR(e.norm(), 0.0, 1e-12);
  // A measurement 0.5 m short along-track and 0.2 m to the left: e = (0.5, 0.2, 0).
  e = RelativePoseCost::Error(xa, xb, {2.5, -0.2, common::DegToRad(10.0)});
  EXPECT_NEAR(e.x(), 0.5, 1e-12);
  EXPECT_NEAR(e.y(), 0.2, 1e-12);
  EXPECT_NEAR(e.z(), 0.0, 1e-12);
}

TEST(RelativePoseCostTest, HeadingErrorIsWrapped) {
  const double xa[3] = {0.0, 0.0, kPi - 0.01};
  const double xb[3] = {0.0, 0.0, -kPi + 0.01};  // 0.02 rad further, across the cut
  const Eigen::Vector3d e = RelativePoseCost::Error(xa, xb, {0.0, 0.0, 0.0});
  EXPECT_NEAR(e.z(), 0.02, 1e-12);
}

TEST(RelativePoseCostTest, WhitenedSquaredNormIsMahalanobisForFullInformation) {
  common::Rng rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d info = RandomInformation(rng);
    Eigen::Matrix3d upper;
    ASSERT_TRUE(UpperCholesky(info, &upper));
    EXPECT_TRUE(upper.isUpperTriangular(1e-15));
    const double xa[3] = {rng.Uniform(), rng.Uniform(), 2 * kPi * (rng.Uniform() - 0.5)};
    const double xb[3] = {rng.Uniform(), rng.Uniform(), 2 * kPi * (rng.Uniform() - 0.5)};
    const common::Pose2 z{0.3, -0.2, 0.1};
    RelativePoseCost cost(z, upper);
    const double* params[2] = {xa, xb};
    Eigen::Vector3d r;
    ASSERT_TRUE(cost.Evaluate(params, r.data(), nullptr));
    const Eigen::Vector3d e = RelativePoseCost::Error(xa, xb, z);
    EXPECT_NEAR(r.squaredNorm(), e.dot(info * e), 1e-9 * (1.0 + e.dot(info * e)));
    // The lower factor (Ceres's pose_graph_2d) is wrong here: L e has another norm in general.
    const Eigen::Matrix3d lower = info.llt().matrixL();
    if (trial == 0) {
      EXPECT_GT(std::abs((lower * e).squaredNorm() - e.dot(info * e)), 1e-6);
    }
  }
}

TEST(RelativePoseCostTest, UpperCholeskyRejectsBadInformation) {
  Eigen::Matrix3d upper;
  Eigen::Matrix3d info = Eigen::Matrix3d::Identity();
  EXPECT_TRUE(UpperCholesky(info, &upper));
  info(2, 2) = 0.0;
  EXPECT_FALSE(UpperCholesky(info, &upper));
  info = Eigen::Matrix3d::Identity();
  info(0, 0) = -1.0;
  EXPECT_FALSE(UpperCholesky(info, &upper));
  info = Eigen::Matrix3d::Identity();
  info(0, 1) = 0.5;  // not symmetric
  EXPECT_FALSE(UpperCholesky(info, &upper));
  info = Eigen::Matrix3d::Identity();
  info(1, 1) = std::nan("");
  EXPECT_FALSE(UpperCholesky(info, &upper));
}

/// The same residual written independently for numeric differentiation.
struct NumericResidual {
  common::Pose2 z;
  Eigen::Matrix3d upper;
  bool operator()(const double* xa, const double* xb, double* residual) const {
    const double c = std::cos(xa[2]), s = std::sin(xa[2]);
    const double dn = xb[0] - xa[0], de = xb[1] - xa[1];
    Eigen::Vector3d e(c * dn + s * de - z.north, -s * dn + c * de - z.east,
                      std::remainder(xb[2] - xa[2] - z.heading, 2 * kPi));
    Eigen::Map<Eigen::Vector3d>(residual, 3) = upper * e;
    return true;
  }
};

TEST(RelativePoseCostTest, JacobiansMatchNumericDifferentiation) {
  common::Rng rng(17);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Matrix3d upper;
    ASSERT_TRUE(UpperCholesky(RandomInformation(rng), &upper));
    const common::Pose2 z{2 * rng.Uniform() - 1, 2 * rng.Uniform() - 1, rng.Uniform() - 0.5};
    double xa[3] = {10 * rng.Uniform(), 10 * rng.Uniform(), 2 * kPi * (rng.Uniform() - 0.5)};
    double xb[3] = {10 * rng.Uniform(), 10 * rng.Uniform(), 2 * kPi * (rng.Uniform() - 0.5)};
    // Keep the heading error away from the cut at +-pi, where no derivative exists.
    if (std::abs(std::remainder(xb[2] - xa[2] - z.heading, 2 * kPi)) > 3.0) continue;
    RelativePoseCost analytic(z, upper);
    ceres::NumericDiffCostFunction<NumericResidual, ceres::CENTRAL, 3, 3, 3> numeric(
        new NumericResidual{z, upper});
    const double* params[2] = {xa, xb};
    Eigen::Vector3d ra, rn;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> ja[2], jn[2];
    double* jac_a[2] = {ja[0].data(), ja[1].data()};
    double* jac_n[2] = {jn[0].data(), jn[1].data()};
    ASSERT_TRUE(analytic.Evaluate(params, ra.data(), jac_a));
    ASSERT_TRUE(numeric.Evaluate(params, rn.data(), jac_n));
    EXPECT_NEAR((ra - rn).norm(), 0.0, 1e-9);
    for (int b = 0; b < 2; ++b) {
      EXPECT_NEAR((ja[b] - jn[b]).norm(), 0.0, 1e-6 * (1.0 + jn[b].norm())) << "block " << b;
    }
  }
}

TEST(CoupledRelativePoseCostTest, JacobiansMatchNumericDifferentiation) {
  // Two coupled scalars (a heading-rate bias and a distance scale) shift the measurement.
  common::Rng rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix3d upper;
    ASSERT_TRUE(UpperCholesky(RandomInformation(rng), &upper));
    const common::Pose2 z{2 * rng.Uniform() - 1, 2 * rng.Uniform() - 1, rng.Uniform() - 0.5};
    const std::vector<Eigen::Vector3d> couplings = {
        Eigen::Vector3d(rng.Uniform() - 0.5, 3 * rng.Uniform(), -20.0),
        Eigen::Vector3d(-20.0 * rng.Uniform(), rng.Uniform() - 0.5, 0.0)};
    double xa[3] = {10 * rng.Uniform(), 10 * rng.Uniform(), rng.Uniform() - 0.5};
    double xb[3] = {10 * rng.Uniform(), 10 * rng.Uniform(), rng.Uniform() - 0.5};
    double bias[1] = {0.01 * (rng.Uniform() - 0.5)}, scale[1] = {0.02 * (rng.Uniform() - 0.5)};
    const CoupledRelativePoseCost cost(z, upper, couplings);
    ASSERT_EQ(cost.parameter_block_sizes().size(), 4u);
    const double* params[4] = {xa, xb, bias, scale};
    Eigen::Vector3d r;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> jpose[2];
    Eigen::Vector3d jscalar[2];
    double* jacobians[4] = {jpose[0].data(), jpose[1].data(), jscalar[0].data(), jscalar[1].data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), jacobians));
    // The residual is RelativePoseCost's with the measurement z + J b + J s.
    const double* scalars[2] = {bias, scale};
    EXPECT_NEAR((r - upper * CoupledRelativePoseCost::Error(xa, xb, z, couplings, scalars)).norm(),
                0.0, 1e-12);
    const common::Pose2 shifted{z.north + couplings[0].x() * bias[0] + couplings[1].x() * scale[0],
                                z.east + couplings[0].y() * bias[0] + couplings[1].y() * scale[0],
                                z.heading + couplings[0].z() * bias[0]};
    EXPECT_NEAR((r - upper * RelativePoseCost::Error(xa, xb, shifted)).norm(), 0.0, 1e-12);
    // Central differences over every parameter.
    double* blocks[4] = {xa, xb, bias, scale};
    const int sizes[4] = {3, 3, 1, 1};
    for (int b = 0; b < 4; ++b) {
      for (int k = 0; k < sizes[b]; ++k) {
        const double h = 1e-6, saved = blocks[b][k];
        Eigen::Vector3d plus, minus;
        blocks[b][k] = saved + h;
        ASSERT_TRUE(cost.Evaluate(params, plus.data(), nullptr));
        blocks[b][k] = saved - h;
        ASSERT_TRUE(cost.Evaluate(params, minus.data(), nullptr));
        blocks[b][k] = saved;
        const Eigen::Vector3d numeric = (plus - minus) / (2 * h);
        const Eigen::Vector3d analytic =
            b < 2 ? Eigen::Vector3d(jpose[b].col(k)) : jscalar[b - 2];
        EXPECT_NEAR((analytic - numeric).norm(), 0.0, 1e-5 * (1.0 + numeric.norm()))
            << "block " << b << " column " << k;
      }
    }
  }
}

TEST(RelativePoseCostTest, GradientCheckerWithManifoldAgrees) {
  common::Rng rng(23);
  Pose2Manifold manifold;
  std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3d upper;
    ASSERT_TRUE(UpperCholesky(RandomInformation(rng), &upper));
    RelativePoseCost cost({0.5, 0.1, 0.2}, upper);
    ceres::NumericDiffOptions numeric_options;
    ceres::GradientChecker checker(&cost, &manifolds, numeric_options);
    // Headings near +-pi on purpose: the manifold wraps, the residual's error stays small.
    double xa[3] = {rng.Uniform(), rng.Uniform(), kPi - 0.05 * rng.Uniform()};
    double xb[3] = {rng.Uniform() + 0.5, rng.Uniform(), -kPi + 0.05 * rng.Uniform()};
    const double* params[2] = {xa, xb};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-7, &results)) << results.error_log;
  }
}

TEST(AngleManifoldTest, InvariantsHoldNearPlusMinusPi) {
  AngleManifold manifold;
  const double eps = 1e-2;  // numeric Jacobians (Ridders) need steps that stay off the cut
  const double points[][3] = {
      // x, delta, y
      {kPi - eps, 0.5 * eps, -kPi + eps},
      {-kPi + eps, -0.5 * eps, kPi - eps},
      {kPi - 0.1, 0.3, -kPi + 0.2},
      {-kPi + 0.1, -0.3, kPi - 0.2},
      {0.0, 1.0, 3.0},
      {2.0, -3.0, -2.5},
  };
  using namespace ceres;  // the invariant macro names Ceres's matchers unqualified
  for (const auto& p : points) {
    Vector x(1), delta(1), y(1);
    x[0] = p[0];
    delta[0] = p[1];
    y[0] = p[2];
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

TEST(AngleManifoldTest, MinusNormalisesTheDifference) {
  AngleManifold manifold;
  double d = 0.0;
  const double y = -kPi + 0.01, x = kPi - 0.01;
  ASSERT_TRUE(manifold.Minus(&y, &x, &d));
  EXPECT_NEAR(d, 0.02, 1e-12);  // not -2 pi + 0.02
  const double y2 = kPi - 0.01, x2 = -kPi + 0.01;
  ASSERT_TRUE(manifold.Minus(&y2, &x2, &d));
  EXPECT_NEAR(d, -0.02, 1e-12);
  double out = 0.0;
  const double delta = 0.03;
  ASSERT_TRUE(manifold.Plus(&x, &delta, &out));
  EXPECT_NEAR(out, -kPi + 0.02, 1e-12);
  // Property: Minus always lands in [-pi, pi].
  common::Rng rng(5);
  for (int i = 0; i < 1000; ++i) {
    const double a = 20 * (rng.Uniform() - 0.5), b = 20 * (rng.Uniform() - 0.5);
    ASSERT_TRUE(manifold.Minus(&a, &b, &d));
    EXPECT_LE(std::abs(d), kPi);
    EXPECT_NEAR(std::remainder(d - (a - b), 2 * kPi), 0.0, 1e-9);
  }
}

TEST(Pose2ManifoldTest, InvariantsHoldNearPlusMinusPi) {
  using namespace ceres;  // the invariant macro names Ceres's matchers unqualified
  Vector x(3), delta(3), y(3);
  x << 1.0, -2.0, kPi - 1e-2;
  delta << 0.3, 0.1, 5e-3;
  y << 4.0, 0.5, -kPi + 2e-2;
  {
    Pose2Manifold manifold;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
  {
    // The same as Ceres's own product of R^2 and the angle manifold.
    ProductManifold<EuclideanManifold<2>, AngleManifold> product;
    Pose2Manifold manifold;
    Vector a(3), b(3);
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), a.data()));
    ASSERT_TRUE(product.Plus(x.data(), delta.data(), b.data()));
    EXPECT_NEAR((a - b).norm(), 0.0, 1e-15);
    ASSERT_TRUE(manifold.Minus(y.data(), x.data(), a.data()));
    ASSERT_TRUE(product.Minus(y.data(), x.data(), b.data()));
    EXPECT_NEAR((a - b).norm(), 0.0, 1e-15);
  }
}

}  // namespace
}  // namespace wheelslam::backend
