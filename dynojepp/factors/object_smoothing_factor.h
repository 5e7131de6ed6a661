// Object smoothing factor (paper Eq. 7; constant velocity in the object's
// body frame). With L_i = H_i * L_e the object pose at frame i:
//   D_{k-1} = L_{k-2}^{-1} * L_{k-1},   D_k = L_{k-1}^{-1} * L_k,
//   r = sqrt_info * Log(D_{k-1}^{-1} * D_k)                          [6]
// Blocks: H_{k-2} [7], H_{k-1} [7], H_k [7] (^W_e H motions of one object,
//         geometry/se3.h). L_e (the object's embedded frame) is stored.
//
// Create() returns analytic Jacobians (issue #8). With E = D_{k-1}^{-1} D_k
// = L_e^{-1} H_{k-1}^{-1} H_{k-2} H_{k-1}^{-1} H_k L_e, xi = Log(E), the
// motions perturbed on the right (H Exp([rho; phi])), Ad the SE(3) adjoint
// and J_r^{-1} the inverse right Jacobian of SE(3):
//   dr/dH_k     = S J_r^{-1}(xi) Ad(L_e^{-1}),
//   dr/dH_{k-2} = S J_r^{-1}(xi) Ad(D_k^{-1}) Ad(L_e^{-1}),
//   dr/dH_{k-1} = -S J_r^{-1}(xi) (Ad(E^{-1}) + Ad(D_k^{-1})) Ad(L_e^{-1});
// The analytic cost also writes these directly in the motions' tangent
// spaces (TangentJacobians, geometry/tangent_jacobians.h, for SchurLm).
// CreateAutoDiff() the autodiff reference of the functor below (compared in
// test/factors/analytic_jacobian_test.cc).
#ifndef DYNOJEPP_FACTORS_OBJECT_SMOOTHING_FACTOR_H_
#define DYNOJEPP_FACTORS_OBJECT_SMOOTHING_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// The body-frame increments D_{k-1} = L_{k-2}^{-1} * L_{k-1} and
// D_k = L_{k-1}^{-1} * L_k of an object's poses L_i = H_i * L_e at three
// consecutive frames (motion blocks as in the file comment).
template <typename T>
void ObjectIncrements(const T* motion_k2,
                      const T* motion_k1,
                      const T* motion_k,
                      const SE3<T>& L_e,
                      SE3<T>* D_k1,
                      SE3<T>* D_k) {
  const SE3<T> L_k2 = SE3<T>::FromArray(motion_k2) * L_e;
  const SE3<T> L_k1 = SE3<T>::FromArray(motion_k1) * L_e;
  const SE3<T> L_k = SE3<T>::FromArray(motion_k) * L_e;
  *D_k1 = L_k2.inverse() * L_k1;
  *D_k = L_k1.inverse() * L_k;
}

struct ObjectSmoothingFactor {
  ObjectSmoothingFactor(const SE3d& L_e, const Matrix6d& sqrt_info)
      : L_e_(L_e), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* motion_k2,
                  const T* motion_k1,
                  const T* motion_k,
                  T* residual) const {
    SE3<T> D_k1, D_k;
    ObjectIncrements(
        motion_k2, motion_k1, motion_k, L_e_.cast<T>(), &D_k1, &D_k);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_info_.cast<T>() * (D_k1.inverse() * D_k).Log();
    return true;
  }

  // The analytic cost (or the autodiff one if !UseAnalyticJacobians(),
  // factors/jacobian_mode.h).
  static ceres::CostFunction* Create(const SE3d& L_e,
                                     const Matrix6d& sqrt_info);
  // An AutoDiffCostFunction<ObjectSmoothingFactor, 6, 7, 7, 7>.
  static ceres::CostFunction* CreateAutoDiff(const SE3d& L_e,
                                             const Matrix6d& sqrt_info);

 private:
  SE3d L_e_;
  Matrix6d sqrt_info_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_OBJECT_SMOOTHING_FACTOR_H_
