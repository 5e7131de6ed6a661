#include "dynojepp/factors/odometry_factor.h"

#include "ceres/autodiff_cost_function.h"

namespace dynojepp {

ceres::CostFunction* OdometryFactor::Create(const SE3d& Z,
                                            const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<OdometryFactor, 6, 7, 7>(
      new OdometryFactor(Z, sqrt_info));
}

}  // namespace dynojepp
