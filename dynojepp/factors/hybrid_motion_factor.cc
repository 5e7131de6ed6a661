#include "dynojepp/factors/hybrid_motion_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* HybridMotionFactor::Create(
    const Eigen::Vector3d& z_body,
    const Eigen::Matrix3d& sqrt_info,
    const SE3d& L_e) {
  return new ceres::AutoDiffCostFunction<HybridMotionFactor, 3, 7, 7, 3>(
      new HybridMotionFactor(z_body, sqrt_info, L_e));
}

}  // namespace dynojepp
