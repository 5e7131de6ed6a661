// Prior on a pose (the first robot pose; the keyframe motion H_e = I of an
// object):
//   r = sqrt_info * Log(Z^{-1} * X)                                  [6]
// Blocks: X [7] (geometry/se3.h). The residual is the right-perturbation
// tangent of X at Z, so sqrt_info is the square root of the information of
// that tangent.
#ifndef DYNOJEPP_FACTORS_POSE_PRIOR_FACTOR_H_
#define DYNOJEPP_FACTORS_POSE_PRIOR_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct PosePriorFactor {
  PosePriorFactor(const SE3d& Z, const Matrix6d& sqrt_info)
      : Z_inv_(Z.inverse()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const SE3<T> X = SE3<T>::FromArray(pose);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_info_.cast<T>() * (Z_inv_.cast<T>() * X).Log();
    return true;
  }

  // An AutoDiffCostFunction<PosePriorFactor, 6, 7>.
  static ceres::CostFunction* Create(const SE3d& Z, const Matrix6d& sqrt_info);

 private:
  SE3d Z_inv_;
  Matrix6d sqrt_info_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_POSE_PRIOR_FACTOR_H_
