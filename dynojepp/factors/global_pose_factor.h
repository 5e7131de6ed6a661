// Low-rate global localisation ("GPS") on a robot pose:
//   r = [sqrt_info_p * (t(X_k) - p);                                 [3]
//        (wrap(yaw(X_k) - yaw)) / sigma_yaw]                          [1,
//        optional]
// Blocks: X_k = T_world_body [7] (geometry/se3.h).
// yaw(X) = atan2(R(1,0), R(0,0)), the heading of the body x axis in the world
// (z up), as in geometry/se2.h; the difference is wrapped to (-pi, pi] as
// atan2(sin d, cos d) so that it stays smooth across the cut.
#ifndef DYNOJEPP_FACTORS_GLOBAL_POSE_FACTOR_H_
#define DYNOJEPP_FACTORS_GLOBAL_POSE_FACTOR_H_

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct GlobalPoseFactor {
  // use_yaw = false: position only (3 residuals).
  GlobalPoseFactor(const Eigen::Vector3d& p_world,
                   const Eigen::Matrix3d& sqrt_info_position,
                   bool use_yaw,
                   double yaw,
                   double sigma_yaw)
      : p_world_(p_world),
        sqrt_info_position_(sqrt_info_position),
        use_yaw_(use_yaw),
        yaw_(yaw),
        inv_sigma_yaw_(use_yaw ? 1.0 / sigma_yaw : 0.0) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    const SE3<T> X = SE3<T>::FromArray(pose);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_info_position_.cast<T>() * (X.translation() - p_world_.cast<T>());
    if (use_yaw_) {
      const Eigen::Matrix<T, 3, 3> R = X.rotation().toRotationMatrix();
      const T d = atan2(R(1, 0), R(0, 0)) - T(yaw_);
      residual[3] = atan2(sin(d), cos(d)) * T(inv_sigma_yaw_);
    }
    return true;
  }

  int num_residuals() const { return use_yaw_ ? 4 : 3; }

  // Position only: AutoDiffCostFunction<GlobalPoseFactor, 3, 7>.
  static ceres::CostFunction* CreatePosition(
      const Eigen::Vector3d& p_world,
      const Eigen::Matrix3d& sqrt_info_position);
  // Position and yaw: AutoDiffCostFunction<GlobalPoseFactor, 4, 7>.
  static ceres::CostFunction* CreatePositionYaw(
      const Eigen::Vector3d& p_world,
      const Eigen::Matrix3d& sqrt_info_position,
      double yaw,
      double sigma_yaw);

 private:
  Eigen::Vector3d p_world_;
  Eigen::Matrix3d sqrt_info_position_;
  bool use_yaw_;
  double yaw_;
  double inv_sigma_yaw_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_GLOBAL_POSE_FACTOR_H_
