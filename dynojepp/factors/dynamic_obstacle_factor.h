// Dynamic obstacle factor (paper Sec. V-F, Eq. 11): keeps a planned robot
// pose away from a predicted object,
//
//   eps = d_ros - | p_robot - p_obj |_xy
//   r   = weight * max(0, eps)                                  [1]
//
// p_robot = (x, y) of the planned pose x_{k+i} [3]; p_obj = x-y of the
// translation of H_{k+i} * L_e (the object's CoM, paper Eq. 6), with H the
// predicted object motion block [7] and L_e a constant SE(3) stored in the
// factor. The comparison is in the ground plane. d_ros is the sum of the
// robot and object radii plus a safety offset. The range is evaluated as
// sqrt(|.|^2 + 1e-18) so that coincident positions still give a finite
// derivative (a change of at most 1e-9 m).
//
// Blocks: x [3], H [7]. Under `directed` the flow policy makes H a source;
// C-DynoJEPP adds the same factor owned by prediction with x as a source.
//
// Create() returns analytic Jacobians (issue #8): with g = weight (dx, dy,
// 0) / range where eps > 0 (else 0), dr/dx = -(g_x, g_y, 0) and, as
// p_obj = q * t_e + t with Eigen's q * v = v + 2 w (u x v) + 2 u x (u x v)
// (u = (q_x, q_y, q_z)), dr/dt = g^T, dr/du = g^T 2 (-w [t_e]x + (u.t_e) I
// + u t_e^T - 2 t_e u^T), dr/dw = g^T 2 (u x t_e): the exact derivative of
// the functor, also off the unit sphere. CreateAutoDiff() is the autodiff
// reference (test/factors/dynamic_obstacle_factor_test.cc).
#ifndef DYNOJEPP_FACTORS_DYNAMIC_OBSTACLE_FACTOR_H_
#define DYNOJEPP_FACTORS_DYNAMIC_OBSTACLE_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct DynamicObstacleFactor {
  DynamicObstacleFactor(const SE3d& L_e, double d_ros, double weight)
      : t_e(L_e.translation()), d_ros(d_ros), weight(weight) {}

  template <typename T>
  bool operator()(const T* x, const T* H, T* residual) const {
    using internal::sqrt;
    const Eigen::Matrix<T, 3, 1> p_obj =
        SE3<T>::FromArray(H) * t_e.template cast<T>();
    const T dx = x[0] - p_obj[0];
    const T dy = x[1] - p_obj[1];
    const T range = sqrt(dx * dx + dy * dy + T(1e-18));
    const T eps = T(d_ros) - range;
    residual[0] = eps > T(0.0) ? T(weight) * eps : T(0.0);
    return true;
  }

  // The analytic cost (or the autodiff one if !UseAnalyticJacobians(),
  // factors/jacobian_mode.h), blocks [3, 7], 1 residual.
  static ceres::CostFunction* Create(const SE3d& L_e,
                                     double d_ros,
                                     double weight);
  // An AutoDiffCostFunction<DynamicObstacleFactor, 1, 3, 7>.
  static ceres::CostFunction* CreateAutoDiff(const SE3d& L_e,
                                             double d_ros,
                                             double weight);

  Eigen::Vector3d t_e;
  double d_ros;
  double weight;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_DYNAMIC_OBSTACLE_FACTOR_H_
