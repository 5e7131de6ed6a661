#include "dynojepp/factors/pose_prior_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* PosePriorFactor::Create(const SE3d& Z,
                                             const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<PosePriorFactor, 6, 7>(
      new PosePriorFactor(Z, sqrt_info));
}

}  // namespace dynojepp
