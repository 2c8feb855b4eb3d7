// Robust losses for loop-closure constraints, on the squared whitened residual s = r^T r
// (Ceres's convention: the cost of a constraint is rho(s) / 2).
//   none:   rho(s) = s
//   huber:  rho(s) = s for s <= a^2, 2 a sqrt(s) - a^2 beyond          (ceres::HuberLoss(a))
//   cauchy: rho(s) = a^2 log(1 + s / a^2)                                 (ceres::CauchyLoss(a))
//   dcs:    dynamic covariance scaling (Agarwal et al., ICRA 2013) with its parameter Phi:
//           the constraint's information is scaled by w = min(1, 2 Phi / (Phi + s))^2, the
//           closed-form optimum of the switchable-constraint prior (Suenderhauf and Protzel,
//           IROS 2012). As a loss: rho(s) = s for s <= Phi, 3 Phi - 4 Phi^2 / (Phi + s) beyond;
//           rho'(s) = w, so Ceres's iteratively reweighted solve applies exactly the DCS weights.
//           rho is bounded (by 3 Phi): a false closure far from consistent costs a constant.
#pragma once

#include <ceres/loss_function.h>

#include <memory>
#include <string>

namespace wheelslam::backend {

enum class LossKind { kNone, kHuber, kCauchy, kDcs };

/// "none" | "huber" | "cauchy" | "dcs"; returns false for anything else.
bool ParseLossKind(const std::string& text, LossKind* kind);
std::string LossKindName(LossKind kind);

class DcsLoss final : public ceres::LossFunction {
 public:
  explicit DcsLoss(double phi) : phi_(phi) {}
  void Evaluate(double s, double rho[3]) const override;

 private:
  double phi_;
};

/// The loss for `kind` with scale `a` (Huber, Cauchy) or Phi (DCS); nullptr for kNone.
std::unique_ptr<ceres::LossFunction> MakeLoss(LossKind kind, double scale);

/// rho'(s): the weight the loss gives a constraint with squared whitened residual s.
double LossWeight(LossKind kind, double scale, double s);

}  // namespace wheelslam::backend
