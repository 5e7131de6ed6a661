// Acceleration cost factor of the planner (paper Sec. V-D): a unary cost
// r_c = a_k that favours constant velocity,
//
//   r = sqrt_info .* a_k                                       [2]
//
// Blocks: a_k [2].
#ifndef DYNOJEPP_FACTORS_ACCELERATION_COST_FACTOR_H_
#define DYNOJEPP_FACTORS_ACCELERATION_COST_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"

namespace dynojepp {

struct AccelerationCostFactor {
  explicit AccelerationCostFactor(const Eigen::Vector2d& sqrt_info)
      : sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* a, T* residual) const {
    residual[0] = sqrt_info[0] * a[0];
    residual[1] = sqrt_info[1] * a[1];
    return true;
  }

  // Autodiff cost with block [2] and 2 residuals.
  static ceres::CostFunction* Create(const Eigen::Vector2d& sqrt_info);

  Eigen::Vector2d sqrt_info;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_ACCELERATION_COST_FACTOR_H_
