#include "backend/robust_loss.h"

#include <algorithm>
#include <cmath>

namespace wheelslam::backend {

void DcsLoss::Evaluate(double s, double rho[3]) const {
  if (s <= phi_) {
    rho[0] = s;
    rho[1] = 1.0;
    rho[2] = 0.0;
    return;
  }
  const double sum = phi_ + s;
  const double scale = 2.0 * phi_ / sum;  // DCS scale on the residual
  rho[0] = 3.0 * phi_ - 4.0 * phi_ * phi_ / sum;
  rho[1] = scale * scale;
  rho[2] = -2.0 * rho[1] / sum;
}

std::unique_ptr<ceres::LossFunction> MakeLoss(LossKind kind, double scale) {
  switch (kind) {
    case LossKind::kNone:
      return nullptr;
    case LossKind::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case LossKind::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case LossKind::kDcs:
      return std::make_unique<DcsLoss>(scale);
  }
  return nullptr;
}

double LossWeight(LossKind kind, double scale, double s) {
  switch (kind) {
    case LossKind::kNone:
      return 1.0;
    case LossKind::kHuber:
      return s <= scale * scale ? 1.0 : scale / std::sqrt(s);
    case LossKind::kCauchy:
      return 1.0 / (1.0 + s / (scale * scale));
    case LossKind::kDcs: {
      const double w = std::min(1.0, 2.0 * scale / (scale + s));
      return w * w;
    }
  }
  return 1.0;
}

}  // namespace wheelslam::backend
