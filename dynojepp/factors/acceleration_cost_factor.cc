#include "dynojepp/factors/acceleration_cost_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* AccelerationCostFactor::Create(
    const Eigen::Vector2d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<AccelerationCostFactor, 2, 2>(
      new AccelerationCostFactor(sqrt_info));
}

}  // namespace dynojepp
