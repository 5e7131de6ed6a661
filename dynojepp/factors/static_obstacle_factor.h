// Static obstacle factor (paper Sec. V-E, Eq. 10): a hinge on the signed
// distance of a position to the static map,
//
//   r = weight * max(0, d_os - esdf(p))                        [1]
//
// d_os is the robot (or object) radius plus a safety offset; esdf is the
// bicubic ESDF of map/esdf.h (outside the map is occupied). Note that the
// ESDF is a cell-centre distance: include resolution / 2 in d_os (esdf.h).
//
// Blocks, by functor:
//  * StaticObstacleFactor: a planned planar pose x [3]; p = (x, y).
//  * StaticObstacleMotionFactor: a predicted object motion H [7] (pose block
//    layout of geometry/se3.h); p = x-y of the translation of H * L_e, the
//    object's CoM (paper Eq. 6); L_e is a constant stored in the factor.
// The Esdf is not owned and must outlive the factor.
#ifndef DYNOJEPP_FACTORS_STATIC_OBSTACLE_FACTOR_H_
#define DYNOJEPP_FACTORS_STATIC_OBSTACLE_FACTOR_H_

#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/map/esdf.h"

namespace dynojepp {

template <typename T>
T StaticObstacleResidual(
    const Esdf& esdf, double d_os, double weight, const T& x, const T& y) {
  const T d = esdf.Sample(x, y);
  return d < T(d_os) ? T(weight) * (T(d_os) - d) : T(0.0);
}

struct StaticObstacleFactor {
  StaticObstacleFactor(const Esdf* esdf, double d_os, double weight)
      : esdf(esdf), d_os(d_os), weight(weight) {}

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = StaticObstacleResidual(*esdf, d_os, weight, x[0], x[1]);
    return true;
  }

  // Autodiff cost with block [3] and 1 residual.
  static ceres::CostFunction* Create(const Esdf* esdf,
                                     double d_os,
                                     double weight);

  const Esdf* esdf;
  double d_os;
  double weight;
};

struct StaticObstacleMotionFactor {
  StaticObstacleMotionFactor(const Esdf* esdf,
                             const SE3d& L_e,
                             double d_os,
                             double weight)
      : esdf(esdf), t_e(L_e.translation()), d_os(d_os), weight(weight) {}

  template <typename T>
  bool operator()(const T* H, T* residual) const {
    // translation(H * L_e) = H * t(L_e).
    const Eigen::Matrix<T, 3, 1> p =
        SE3<T>::FromArray(H) * t_e.template cast<T>();
    residual[0] = StaticObstacleResidual(*esdf, d_os, weight, p[0], p[1]);
    return true;
  }

  // Autodiff cost with block [7] and 1 residual.
  static ceres::CostFunction* Create(const Esdf* esdf,
                                     const SE3d& L_e,
                                     double d_os,
                                     double weight);

  const Esdf* esdf;
  Eigen::Vector3d t_e;
  double d_os;
  double weight;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_STATIC_OBSTACLE_FACTOR_H_
