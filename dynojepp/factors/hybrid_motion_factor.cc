#include "dynojepp/factors/hybrid_motion_factor.h"

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/factors/tangent_cost_function.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class HybridMotionCost final
    : public TangentSizedCostFunction<HybridMotionCost, 3, 7, 7, 3> {
 public:
  HybridMotionCost(const Eigen::Vector3d& z_body,
                   const Eigen::Matrix3d& sqrt_info,
                   const SE3d& L_e)
      : z_body_(z_body),
        sqrt_info_(sqrt_info),
        R_world_e_(L_e.rotation().toRotationMatrix()),
        t_world_e_(L_e.translation()) {}

  int TangentSize(int i) const override { return i == 2 ? 3 : 6; }

 private:
  friend TangentSizedCostFunction<HybridMotionCost, 3, 7, 7, 3>;

  // The residual and Jacobians; the pose's and the motion's in their
  // tangent spaces, pose [-S, S [m_body]x] and motion
  // [S R_X^T R_H, -S R_X^T R_H [p]x] (tangent), or those times
  // SE3Manifold::MinusJacobian (ambient, for Ceres).
  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool tangent) const {
    const double* pose = parameters[0];
    const double* motion = parameters[1];
    const Eigen::Map<const Eigen::Vector3d> t_X(pose);
    const Eigen::Map<const Eigen::Vector3d> t_H(motion);
    const Eigen::Matrix3d R_X =
        Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5])
            .toRotationMatrix();
    const Eigen::Matrix3d R_H =
        Eigen::Quaterniond(motion[6], motion[3], motion[4], motion[5])
            .toRotationMatrix();
    const Eigen::Map<const Eigen::Vector3d> m_object(parameters[2]);
    const Eigen::Vector3d p = R_world_e_ * m_object + t_world_e_;
    const Eigen::Vector3d m_world = R_H * p + t_H;
    const Eigen::Vector3d m_body = R_X.transpose() * (m_world - t_X);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = sqrt_info_ * (m_body - z_body_);
    if (jacobians == nullptr) return true;
    using TangentJacobian = Eigen::Matrix<double, 3, 6, Eigen::RowMajor>;
    const Eigen::Matrix3d S_RXt = sqrt_info_ * R_X.transpose();
    if (jacobians[0] != nullptr) {
      const Eigen::Matrix3d J_phi = sqrt_info_ * internal::Hat(m_body);
      if (tangent) {
        Eigen::Map<TangentJacobian> J(jacobians[0]);
        J.leftCols<3>() = -sqrt_info_;
        J.rightCols<3>() = J_phi;
      } else {
        internal::PoseTangentToAmbient<3>(
            pose, Eigen::Matrix3d(-S_RXt), J_phi, jacobians[0]);
      }
    }
    const Eigen::Matrix3d S_RXt_RH = S_RXt * R_H;
    if (jacobians[1] != nullptr) {
      const Eigen::Matrix3d J_phi = -S_RXt_RH * internal::Hat(p);
      if (tangent) {
        Eigen::Map<TangentJacobian> J(jacobians[1]);
        J.leftCols<3>() = S_RXt_RH;
        J.rightCols<3>() = J_phi;
      } else {
        // d/drho = S R_X^T R_H, mapped to the ambient translation: times
        // R_H^T.
        internal::PoseTangentToAmbient<3>(motion, S_RXt, J_phi, jacobians[1]);
      }
    }
    if (jacobians[2] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[2]);
      J = S_RXt_RH * R_world_e_;
    }
    return true;
  }

 private:
  Eigen::Vector3d z_body_;
  Eigen::Matrix3d sqrt_info_;
  Eigen::Matrix3d R_world_e_;
  Eigen::Vector3d t_world_e_;
};

}  // namespace

ceres::CostFunction* HybridMotionFactor::Create(
    const Eigen::Vector3d& z_body,
    const Eigen::Matrix3d& sqrt_info,
    const SE3d& L_e) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(z_body, sqrt_info, L_e);
  return new HybridMotionCost(z_body, sqrt_info, L_e);
}

ceres::CostFunction* HybridMotionFactor::CreateAutoDiff(
    const Eigen::Vector3d& z_body,
    const Eigen::Matrix3d& sqrt_info,
    const SE3d& L_e) {
  return new ceres::AutoDiffCostFunction<HybridMotionFactor, 3, 7, 7, 3>(
      new HybridMotionFactor(z_body, sqrt_info, L_e));
}

}  // namespace dynojepp
