#include "dynojepp/factors/dynamic_obstacle_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* DynamicObstacleFactor::Create(const SE3d& L_e,
                                                   double d_ros,
                                                   double weight) {
  return new ceres::AutoDiffCostFunction<DynamicObstacleFactor, 1, 3, 7>(
      new DynamicObstacleFactor(L_e, d_ros, weight));
}

}  // namespace dynojepp
