#include "dynojepp/factors/unicycle_motion_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* UnicycleMotionFactor::Create(double dt,
                                                  const Vector5d& sqrt_info) {
  return new ceres::
      AutoDiffCostFunction<UnicycleMotionFactor, 5, 3, 3, 2, 2, 2>(
          new UnicycleMotionFactor(dt, sqrt_info));
}

ceres::CostFunction* UnicycleMotionSE3Factor::Create(
    double dt, const Vector5d& sqrt_info) {
  return new ceres::
      AutoDiffCostFunction<UnicycleMotionSE3Factor, 5, 7, 3, 2, 2, 2>(
          new UnicycleMotionSE3Factor(dt, sqrt_info));
}

}  // namespace dynojepp
