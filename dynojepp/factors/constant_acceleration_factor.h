// Constant-acceleration factor of the planner (paper Sec. V-D): smooths the
// control inputs, r_ca = a_k - a_{k-1},
//
//   r = sqrt_info .* (a_k - a_{k-1})                           [2]
//
// Blocks: a_{k-1} [2], a_k [2]. At the first step a_{k-1} is the previously
// applied acceleration (a known block; the flow policy may make it a source).
#ifndef DYNOJEPP_FACTORS_CONSTANT_ACCELERATION_FACTOR_H_
#define DYNOJEPP_FACTORS_CONSTANT_ACCELERATION_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"

namespace dynojepp {

struct ConstantAccelerationFactor {
  explicit ConstantAccelerationFactor(const Eigen::Vector2d& sqrt_info)
      : sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* a_prev, const T* a, T* residual) const {
    residual[0] = sqrt_info[0] * (a[0] - a_prev[0]);
    residual[1] = sqrt_info[1] * (a[1] - a_prev[1]);
    return true;
  }

  // Autodiff cost with blocks [2, 2] and 2 residuals.
  static ceres::CostFunction* Create(const Eigen::Vector2d& sqrt_info);

  Eigen::Vector2d sqrt_info;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_CONSTANT_ACCELERATION_FACTOR_H_
