// Unicycle motion model factor of the planner (paper Sec. V-D, Eq. 8 and the
// motion model factor r_dyn that follows it):
//
//   f(x_k, v) = [x_k + v dt cos(theta_k + w dt / 2),
//                y_k + v dt sin(theta_k + w dt / 2),
//                theta_k + w dt]                   (midpoint heading, Eq. 8)
//   r = sqrt_info .* [ R(theta_{k+1})^T (p_f - p_{k+1}) ]   [2]  (X_{k+1}^-1 f)
//                    [ wrap(theta_f - theta_{k+1})      ]   [1]
//                    [ v_{k+1} - (v_k + a_k dt)        ]   [2]
// with f = f(x_k, v_{k+1}), v = (v, w) linear and angular velocity and a =
// (a_v, a_w). The pose rows are the SE(2) relative pose X_{k+1}^{-1} f written
// as (translation in the frame of x_{k+1}, wrapped heading difference): zero
// exactly when the model holds, equal to the SE(2) logarithm to first order.
//
// Blocks: x_k, x_{k+1} [3] (planar [x, y, theta], geometry/se2.h), v_k,
// v_{k+1} [2], a_k [2]. The current pose x_k may instead be the estimated
// SE(3) pose block [7] (UnicycleMotionSE3Factor), read through ToPlanar; both
// functors share UnicycleMotionResidual.
//
// UnicycleMotionFactor::Create() returns analytic Jacobians (issue #8; the
// planner's most numerous factor): with h = theta_k + w dt / 2, (C, S) =
// (cos h, sin h), (c, s) = (cos theta_{k+1}, sin theta_{k+1}) and
// (dx, dy) = p_f - p_{k+1}, the rotated rows u = c dx + s dy and
// n = -s dx + c dy have
//   d(dx, dy) / d(x_k, y_k) = I,  d(dx, dy) / d theta_k = v dt (-S, C),
//   d(dx, dy) / d v = dt (C, S),  d(dx, dy) / d w = v dt^2 / 2 (-S, C),
//   d(dx, dy) / d(x_{k+1}, y_{k+1}) = -I,  du / d theta_{k+1} = n,
//   dn / d theta_{k+1} = -u,
// the heading row d/d(theta_k, theta_{k+1}, w) = (1, -1, dt) (the wrap has
// slope 1) and the velocity rows are linear. CreateAutoDiff() is the
// autodiff reference (test/factors/unicycle_motion_factor_test.cc). The SE(3)
// variant (one factor per horizon) stays autodiff.
#ifndef DYNOJEPP_FACTORS_UNICYCLE_MOTION_FACTOR_H_
#define DYNOJEPP_FACTORS_UNICYCLE_MOTION_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

using Vector5d = Eigen::Matrix<double, 5, 1>;

// The residual of the file comment; x_k is a planar pose (x, y, theta).
template <typename T>
void UnicycleMotionResidual(const Eigen::Matrix<T, 3, 1>& x_k,
                            const T* x_k1,
                            const T* v_k,
                            const T* v_k1,
                            const T* a_k,
                            double dt,
                            const Vector5d& sqrt_info,
                            T* residual) {
  using internal::cos;
  using internal::sin;
  const T heading_mid = x_k[2] + v_k1[1] * (dt / 2.0);
  const T fx = x_k[0] + v_k1[0] * dt * cos(heading_mid);
  const T fy = x_k[1] + v_k1[0] * dt * sin(heading_mid);
  const T ftheta = x_k[2] + v_k1[1] * dt;
  const T c = cos(x_k1[2]);
  const T s = sin(x_k1[2]);
  const T dx = fx - x_k1[0];
  const T dy = fy - x_k1[1];
  residual[0] = sqrt_info[0] * (c * dx + s * dy);
  residual[1] = sqrt_info[1] * (-s * dx + c * dy);
  residual[2] = sqrt_info[2] * WrapAngle(ftheta - x_k1[2]);
  residual[3] = sqrt_info[3] * (v_k1[0] - (v_k[0] + a_k[0] * dt));
  residual[4] = sqrt_info[4] * (v_k1[1] - (v_k[1] + a_k[1] * dt));
}

// Current pose as a planar block [3] (standalone planner).
struct UnicycleMotionFactor {
  UnicycleMotionFactor(double dt, const Vector5d& sqrt_info)
      : dt(dt), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* x_k,
                  const T* x_k1,
                  const T* v_k,
                  const T* v_k1,
                  const T* a_k,
                  T* residual) const {
    const Eigen::Matrix<T, 3, 1> planar(x_k[0], x_k[1], x_k[2]);
    UnicycleMotionResidual(
        planar, x_k1, v_k, v_k1, a_k, dt, sqrt_info, residual);
    return true;
  }

  // The analytic cost (or the autodiff one if !UseAnalyticJacobians(),
  // factors/jacobian_mode.h), blocks [3, 3, 2, 2, 2], 5 residuals.
  static ceres::CostFunction* Create(double dt, const Vector5d& sqrt_info);
  // An AutoDiffCostFunction<UnicycleMotionFactor, 5, 3, 3, 2, 2, 2>.
  static ceres::CostFunction* CreateAutoDiff(double dt,
                                             const Vector5d& sqrt_info);

  double dt;
  Vector5d sqrt_info;
};

// Current pose as the estimated SE(3) pose block [7] (joint DynoJEPP).
struct UnicycleMotionSE3Factor {
  UnicycleMotionSE3Factor(double dt, const Vector5d& sqrt_info)
      : dt(dt), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* T_world_body_k,
                  const T* x_k1,
                  const T* v_k,
                  const T* v_k1,
                  const T* a_k,
                  T* residual) const {
    const Eigen::Matrix<T, 3, 1> planar =
        ToPlanar(SE3<T>::FromArray(T_world_body_k));
    UnicycleMotionResidual(
        planar, x_k1, v_k, v_k1, a_k, dt, sqrt_info, residual);
    return true;
  }

  // Autodiff cost with blocks [7, 3, 2, 2, 2] and 5 residuals.
  static ceres::CostFunction* Create(double dt, const Vector5d& sqrt_info);

  double dt;
  Vector5d sqrt_info;
};

// Integrates Eq. 8 once: the pose reached from x_k with velocity v in dt.
inline Eigen::Vector3d UnicyclePropagate(const Eigen::Vector3d& x_k,
                                         const Eigen::Vector2d& v,
                                         double dt) {
  const double heading_mid = x_k[2] + v[1] * dt / 2.0;
  return Eigen::Vector3d(x_k[0] + v[0] * dt * std::cos(heading_mid),
                         x_k[1] + v[0] * dt * std::sin(heading_mid),
                         x_k[2] + v[1] * dt);
}

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_UNICYCLE_MOTION_FACTOR_H_
