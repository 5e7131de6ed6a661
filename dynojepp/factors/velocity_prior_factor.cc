#include "dynojepp/factors/velocity_prior_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* VelocityPriorFactor::Create(
    const Eigen::Vector2d& prior, const Eigen::Vector2d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<VelocityPriorFactor, 2, 2>(
      new VelocityPriorFactor(prior, sqrt_info));
}

}  // namespace dynojepp
