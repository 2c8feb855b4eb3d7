// The heading of an SE(2) pose as a Ceres manifold: the circle S^1 parameterised by one angle in
// [-pi, pi]. Plus and Minus wrap the result, so an update across +-pi stays on the circle and the
// difference of two headings is the short way round.
//
// Unlike the AngleManifold of Ceres's pose_graph_2d example (which normalises each operand
// before subtracting, so Minus(-pi + e, pi - e) comes out as -2 pi + 2e), Minus here normalises
// the difference: Minus(y, x) = Wrap(y - x), always in [-pi, pi].
#pragma once

#include <ceres/manifold.h>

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

/// A pose (north, east, heading) as one parameter block: R^2 x the circle, i.e.
/// ceres::ProductManifold<ceres::EuclideanManifold<2>, AngleManifold> written out (the generic
/// product's dispatch showed up in the Smoother's profile; the invariants test covers both).
class Pose2Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    x_plus_delta[0] = x[0] + delta[0];
    x_plus_delta[1] = x[1] + delta[1];
    x_plus_delta[2] = common::WrapAngle(x[2] + delta[2]);
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    for (int i = 0; i < 9; ++i) jacobian[i] = i % 4 == 0 ? 1.0 : 0.0;  // identity, row-major
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    y_minus_x[0] = y[0] - x[0];
    y_minus_x[1] = y[1] - x[1];
    y_minus_x[2] = common::WrapAngle(y[2] - x[2]);
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    for (int i = 0; i < 9; ++i) jacobian[i] = i % 4 == 0 ? 1.0 : 0.0;
    return true;
  }
};

}  // namespace wheelslam::backend
