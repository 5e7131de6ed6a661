#include "dynojepp/factors/goal_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* GoalFactor::Create(const Eigen::Vector3d& goal,
                                        const Eigen::Vector3d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<GoalFactor, 3, 3>(
      new GoalFactor(goal, sqrt_info));
}

}  // namespace dynojepp
