// The heading of an SE(2) pose as a Ceres manifold: the circle S^1 parameterised by one angle in
// [-pi, pi]. Plus and Minus wrap the result, so an update across +-pi stays on the circle and the
// difference of two headings is the short way round.
//
// Unlike the AngleManifold of Ceres's pose_graph_2d example (which normalises each operand
// before subtracting, so Minus(-pi + e, pi - e) comes out as -2 pi + 2e), Minus here normalises
// the difference: Minus(y, x) = Wrap(y - x), always in [-pi, pi].
#pragma once

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include "common/angles.h"

namespace wheelslam::backend {

class AngleManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 1; }
  int TangentSize() const override { return 1; }

  /// x_plus_delta = Wrap(x + delta).
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    x_plus_delta[0] = common::WrapAngle(x[0] + delta[0]);
    return true;
  }
  /// d Plus(x, delta) / d delta at delta = 0: 1.
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    jacobian[0] = 1.0;
    return true;
  }
  /// y_minus_x = Wrap(y - x): the tangent vector taking x to y the short way round.
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    y_minus_x[0] = common::WrapAngle(y[0] - x[0]);
    return true;
  }
  /// d Minus(y, x) / d y at y = x: 1.
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    jacobian[0] = 1.0;
    return true;
  }
};

/// A pose (north, east, heading) as one parameter block: R^2 x the circle.
using Pose2Manifold = ceres::ProductManifold<ceres::EuclideanManifold<2>, AngleManifold>;

}  // namespace wheelslam::backend
