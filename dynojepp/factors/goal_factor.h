// Goal factor of the planner (paper Sec. V-D): r_goal = X_goal^{-1} X_{k+N}
// on the last planned pose, toward the local goal (the carrot),
//
//   r = sqrt_info .* [ R(theta_g)^T (p - p_g)  ]   [2]
//                    [ wrap(theta - theta_g)   ]   [1]
//
// Blocks: x_{k+N} [3] (planar). A zero heading weight leaves the final
// heading free.
#ifndef DYNOJEPP_FACTORS_GOAL_FACTOR_H_
#define DYNOJEPP_FACTORS_GOAL_FACTOR_H_

#include <cmath>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se2.h"

namespace dynojepp {

struct GoalFactor {
  GoalFactor(const Eigen::Vector3d& goal, const Eigen::Vector3d& sqrt_info)
      : goal(goal),
        sqrt_info(sqrt_info),
        cos_goal(std::cos(goal[2])),
        sin_goal(std::sin(goal[2])) {}

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const T dx = x[0] - goal[0];
    const T dy = x[1] - goal[1];
    residual[0] = sqrt_info[0] * (cos_goal * dx + sin_goal * dy);
    residual[1] = sqrt_info[1] * (-sin_goal * dx + cos_goal * dy);
    residual[2] = sqrt_info[2] * WrapAngle(x[2] - goal[2]);
    return true;
  }

  // Autodiff cost with block [3] and 3 residuals.
  static ceres::CostFunction* Create(const Eigen::Vector3d& goal,
                                     const Eigen::Vector3d& sqrt_info);

  Eigen::Vector3d goal;
  Eigen::Vector3d sqrt_info;
  double cos_goal;
  double sin_goal;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_GOAL_FACTOR_H_
