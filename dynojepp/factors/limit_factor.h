// Limit factor on a 2-vector block (velocity (v, w) or acceleration
// (a_v, a_w)), after King et al. (SCATE), as used by the planner (paper
// Sec. V-D): one one-sided hinge per bound,
//
//   r = weight * [max(0, u_0 - upper_0),
//                 max(0, lower_0 - u_0),
//                 max(0, u_1 - upper_1),
//                 max(0, lower_1 - u_1)]                       [4]
//
// zero inside [lower, upper]. Blocks: u [2].
#ifndef DYNOJEPP_FACTORS_LIMIT_FACTOR_H_
#define DYNOJEPP_FACTORS_LIMIT_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"

namespace dynojepp {

struct LimitFactor {
  LimitFactor(const Eigen::Vector2d& lower,
              const Eigen::Vector2d& upper,
              double weight)
      : lower(lower), upper(upper), weight(weight) {}

  template <typename T>
  bool operator()(const T* u, T* residual) const {
    for (int i = 0; i < 2; ++i) {
      residual[2 * i] =
          u[i] > T(upper[i]) ? T(weight) * (u[i] - upper[i]) : T(0.0);
      residual[2 * i + 1] =
          u[i] < T(lower[i]) ? T(weight) * (lower[i] - u[i]) : T(0.0);
    }
    return true;
  }

  // Autodiff cost with block [2] and 4 residuals.
  static ceres::CostFunction* Create(const Eigen::Vector2d& lower,
                                     const Eigen::Vector2d& upper,
                                     double weight);

  Eigen::Vector2d lower;
  Eigen::Vector2d upper;
  double weight;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_LIMIT_FACTOR_H_
