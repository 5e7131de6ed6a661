#include "dynojepp/factors/global_pose_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* GlobalPoseFactor::CreatePosition(
    const Eigen::Vector3d& p_world, const Eigen::Matrix3d& sqrt_info_position) {
  return new ceres::AutoDiffCostFunction<GlobalPoseFactor, 3, 7>(
      new GlobalPoseFactor(p_world, sqrt_info_position, false, 0.0, 1.0));
}

ceres::CostFunction* GlobalPoseFactor::CreatePositionYaw(
    const Eigen::Vector3d& p_world,
    const Eigen::Matrix3d& sqrt_info_position,
    double yaw,
    double sigma_yaw) {
  return new ceres::AutoDiffCostFunction<GlobalPoseFactor, 4, 7>(
      new GlobalPoseFactor(p_world, sqrt_info_position, true, yaw, sigma_yaw));
}

}  // namespace dynojepp
