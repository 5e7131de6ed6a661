#include "dynojepp/factors/constant_acceleration_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* ConstantAccelerationFactor::Create(
    const Eigen::Vector2d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<ConstantAccelerationFactor, 2, 2, 2>(
      new ConstantAccelerationFactor(sqrt_info));
}

}  // namespace dynojepp
