#include "dynojepp/factors/static_point_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* StaticPointFactor::Create(
    const Eigen::Vector3d& z_body, const Eigen::Matrix3d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<StaticPointFactor, 3, 7, 3>(
      new StaticPointFactor(z_body, sqrt_info));
}

}  // namespace dynojepp
