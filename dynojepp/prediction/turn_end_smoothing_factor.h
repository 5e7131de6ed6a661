// Turn-end smoothing factor (map-aware prediction, issue #6): the object
// smoothing factor of paper Eq. 7 for the one predicted frame at which a
// turning object stops turning. With L_i = H_i * L_e the object pose at
// frame i:
//   D_{k-1} = L_{k-2}^{-1} * L_{k-1} = (R, s),   D_k = L_{k-1}^{-1} * L_k,
//   S(D_{k-1}) = (I, R^T * s)                (the straightened increment)
//   r = sqrt_info * Log(S(D_{k-1})^{-1} * D_k)                       [6]
// Its optimum D_k = S(D_{k-1}) keeps the last world displacement
// (t(L_k) - t(L_{k-1}) = t(L_{k-1}) - t(L_{k-2})) and drops the rotation, so
// that the following ordinary smoothing factors continue in a straight line
// (the chord of the last turning step). For a non-rotating D_{k-1} (R = I)
// it is exactly ObjectSmoothingFactor. prediction/map_aware_roll_out.h
// decides at which frame (if any) a prediction uses it.
// Blocks: H_{k-2} [7], H_{k-1} [7], H_k [7] (^W_e H motions of one object,
//         geometry/se3.h). L_e (the object's embedded frame) is stored.
#ifndef DYNOJEPP_PREDICTION_TURN_END_SMOOTHING_FACTOR_H_
#define DYNOJEPP_PREDICTION_TURN_END_SMOOTHING_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// S(D) = (I, R^T s) for D = (R, s): the increment that repeats D's world
// displacement without turning (see the file comment).
template <typename T>
SE3<T> StraightenedIncrement(const SE3<T>& D) {
  return SE3<T>(Eigen::Quaternion<T>::Identity(),
                D.rotation().conjugate() * D.translation());
}

struct TurnEndSmoothingFactor {
  TurnEndSmoothingFactor(const SE3d& L_e, const Matrix6d& sqrt_info)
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
    r = sqrt_info_.cast<T>() *
        (StraightenedIncrement(D_k1).inverse() * D_k).Log();
    return true;
  }

  // An AutoDiffCostFunction<TurnEndSmoothingFactor, 6, 7, 7, 7>.
  static ceres::CostFunction* Create(const SE3d& L_e,
                                     const Matrix6d& sqrt_info);

 private:
  SE3d L_e_;
  Matrix6d sqrt_info_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_TURN_END_SMOOTHING_FACTOR_H_
