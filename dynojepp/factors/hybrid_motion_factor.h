// Hybrid motion factor: a point on a dynamic object (DynoSAM Hybrid
// formulation, paper Sec. V-B and Eq. 5):
//   r = sqrt_info * (X_k^{-1} * H_k * L_e * m_object - z)            [3]
// Blocks: X_k = T_world_body pose [7], H_k = ^W_e H_k object motion [7] (both
//         layout and tangent as in geometry/se3.h), m_object point [3] in
//         the object's embedded frame L_e.
// L_e = T_world_e is the object's embedded frame, fixed when the object (or
// its keyframe) is first seen and stored in the factor (not optimised); the
// object pose is L_k = H_k * L_e. z is the measured point in the body frame.
//
// Create() returns analytic Jacobians (issue #8). With p = L_e m_object,
// m_world = H_k p, m_body = X_k^{-1} m_world, S = sqrt_info and both poses
// perturbed on the right (X Exp([rho; phi])):
//   dr/dX_k = S [-I, [m_body]x],
//   dr/dH_k = S R_X^T R_H [I, -[p]x],
//   dr/dm_object = S R_X^T R_H R_Le;
// CreateAutoDiff() the autodiff reference of the functor below (compared in
// test/factors/analytic_jacobian_test.cc).
#ifndef DYNOJEPP_FACTORS_HYBRID_MOTION_FACTOR_H_
#define DYNOJEPP_FACTORS_HYBRID_MOTION_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct HybridMotionFactor {
  HybridMotionFactor(const Eigen::Vector3d& z_body,
                     const Eigen::Matrix3d& sqrt_info,
                     const SE3d& L_e)
      : z_body_(z_body), sqrt_info_(sqrt_info), L_e_(L_e) {}

  template <typename T>
  bool operator()(const T* pose,
                  const T* motion,
                  const T* point,
                  T* residual) const {
    const SE3<T> T_world_body = SE3<T>::FromArray(pose);
    const SE3<T> H_world_e = SE3<T>::FromArray(motion);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> m_object(point);
    const Eigen::Matrix<T, 3, 1> m_world =
        H_world_e * (L_e_.cast<T>() * Eigen::Matrix<T, 3, 1>(m_object));
    const Eigen::Matrix<T, 3, 1> m_body =
        T_world_body.rotation().conjugate() *
        (m_world - T_world_body.translation());
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_info_.cast<T>() * (m_body - z_body_.cast<T>());
    return true;
  }

  // The analytic cost (or the autodiff one if !UseAnalyticJacobians(),
  // factors/jacobian_mode.h).
  static ceres::CostFunction* Create(const Eigen::Vector3d& z_body,
                                     const Eigen::Matrix3d& sqrt_info,
                                     const SE3d& L_e);
  // An AutoDiffCostFunction<HybridMotionFactor, 3, 7, 7, 3>.
  static ceres::CostFunction* CreateAutoDiff(const Eigen::Vector3d& z_body,
                                             const Eigen::Matrix3d& sqrt_info,
                                             const SE3d& L_e);

 private:
  Eigen::Vector3d z_body_;
  Eigen::Matrix3d sqrt_info_;
  SE3d L_e_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_HYBRID_MOTION_FACTOR_H_
