#include "dynojepp/factors/limit_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* LimitFactor::Create(const Eigen::Vector2d& lower,
                                         const Eigen::Vector2d& upper,
                                         double weight) {
  return new ceres::AutoDiffCostFunction<LimitFactor, 4, 2>(
      new LimitFactor(lower, upper, weight));
}

}  // namespace dynojepp
