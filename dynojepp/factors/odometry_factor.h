// Odometry (relative pose) factor:
//   r = sqrt_info * Log(Z^{-1} * X_{k-1}^{-1} * X_k)                 [6]
// Blocks: X_{k-1} [7], X_k [7] (T_world_body poses, geometry/se3.h).
// Z = T_{body_{k-1}}_{body_k} is the measured motion of the body between the
// two frames; the residual is in Z's tangent [rho; phi] (right convention),
// so sqrt_info is the square root of the information of a right perturbation
// of Z.
//
// Create() returns analytic Jacobians (issue #8): with E = Z^{-1} X_{k-1}^{-1}
// X_k, xi = Log(E), the poses perturbed on the right (X Exp([rho; phi])),
// J_r^{-1} the inverse right Jacobian of SE(3) and Ad the adjoint
// (geometry/se3_jacobians.h):
//   dr/dX_k     =  S J_r^{-1}(xi),
//   dr/dX_{k-1} = -S J_r^{-1}(xi) Ad(X_k^{-1} X_{k-1}),
// written in the tangent spaces (TangentJacobians, for SchurLm) or times
// SE3Manifold::MinusJacobian (ambient, for Ceres). CreateAutoDiff() is the
// autodiff reference of the functor below (compared in
// test/factors/analytic_jacobian_test.cc).
#ifndef DYNOJEPP_FACTORS_ODOMETRY_FACTOR_H_
#define DYNOJEPP_FACTORS_ODOMETRY_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct OdometryFactor {
  OdometryFactor(const SE3d& Z, const Matrix6d& sqrt_info)
      : Z_inv_(Z.inverse()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* pose_prev, const T* pose, T* residual) const {
    const SE3<T> X_prev = SE3<T>::FromArray(pose_prev);
    const SE3<T> X = SE3<T>::FromArray(pose);
    const Eigen::Matrix<T, 6, 1> e =
        (Z_inv_.cast<T>() * (X_prev.inverse() * X)).Log();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_info_.cast<T>() * e;
    return true;
  }

  // The analytic cost (or the autodiff one if !UseAnalyticJacobians(),
  // factors/jacobian_mode.h).
  static ceres::CostFunction* Create(const SE3d& Z, const Matrix6d& sqrt_info);
  // An AutoDiffCostFunction<OdometryFactor, 6, 7, 7>.
  static ceres::CostFunction* CreateAutoDiff(const SE3d& Z,
                                             const Matrix6d& sqrt_info);

  const SE3d& Z_inv() const { return Z_inv_; }
  const Matrix6d& sqrt_info() const { return sqrt_info_; }

 private:
  SE3d Z_inv_;
  Matrix6d sqrt_info_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_ODOMETRY_FACTOR_H_
