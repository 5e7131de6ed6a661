// Prior on a 2-vector planning block (paper Sec. V-D): the known current
// velocity v_k and the previously applied acceleration a_{k-1} are fixed by
// prior factors,
//
//   r = sqrt_info .* (u - u_prior)                             [2]
//
// Blocks: u [2] (v_k or a_{k-1}).
#ifndef DYNOJEPP_FACTORS_VELOCITY_PRIOR_FACTOR_H_
#define DYNOJEPP_FACTORS_VELOCITY_PRIOR_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"

namespace dynojepp {

struct VelocityPriorFactor {
  VelocityPriorFactor(const Eigen::Vector2d& prior,
                      const Eigen::Vector2d& sqrt_info)
      : prior(prior), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* u, T* residual) const {
    residual[0] = sqrt_info[0] * (u[0] - prior[0]);
    residual[1] = sqrt_info[1] * (u[1] - prior[1]);
    return true;
  }

  // Autodiff cost with block [2] and 2 residuals.
  static ceres::CostFunction* Create(const Eigen::Vector2d& prior,
                                     const Eigen::Vector2d& sqrt_info);

  Eigen::Vector2d prior;
  Eigen::Vector2d sqrt_info;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_VELOCITY_PRIOR_FACTOR_H_
