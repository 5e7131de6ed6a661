// Static point measurement (DynoSAM point factor, paper Sec. V-B):
//   r = sqrt_info * (X_k^{-1} * m_world - z)                         [3]
// Blocks: X_k = T_world_body pose [7] (layout and tangent in geometry/se3.h),
//         m_world static point [3].
// z is the measured point in the body frame of X_k (the Estimator maps camera
// measurements through T_body_camera first). sqrt_info is the upper-triangular
// square root of the information of z; a Huber loss is added by the caller.
#ifndef DYNOJEPP_FACTORS_STATIC_POINT_FACTOR_H_
#define DYNOJEPP_FACTORS_STATIC_POINT_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct StaticPointFactor {
  StaticPointFactor(const Eigen::Vector3d& z_body,
                    const Eigen::Matrix3d& sqrt_info)
      : z_body_(z_body), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    const SE3<T> T_world_body = SE3<T>::FromArray(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> m_world(point);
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
                                     const Eigen::Matrix3d& sqrt_info);
  // An AutoDiffCostFunction<StaticPointFactor, 3, 7, 3>.
  static ceres::CostFunction* CreateAutoDiff(const Eigen::Vector3d& z_body,
                                             const Eigen::Matrix3d& sqrt_info);

 private:
  Eigen::Vector3d z_body_;
  Eigen::Matrix3d sqrt_info_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_STATIC_POINT_FACTOR_H_
