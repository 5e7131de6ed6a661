#include "dynojepp/factors/static_point_factor.h"

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/factors/tangent_cost_function.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class StaticPointCost final
    : public TangentSizedCostFunction<StaticPointCost, 3, 7, 3> {
 public:
  StaticPointCost(const Eigen::Vector3d& z_body,
                  const Eigen::Matrix3d& sqrt_info)
      : z_body_(z_body), sqrt_info_(sqrt_info) {}

  int TangentSize(int i) const override { return i == 0 ? 6 : 3; }

 private:
  friend TangentSizedCostFunction<StaticPointCost, 3, 7, 3>;

  // The residual and Jacobians; the pose's in its tangent space
  // [J_rho J_phi] = [-S, S [m_body]x] (tangent) or that times
  // SE3Manifold::MinusJacobian (ambient, for Ceres).
  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool tangent) const {
    const double* pose = parameters[0];
    const Eigen::Map<const Eigen::Vector3d> t_world_body(pose);
    const Eigen::Quaterniond q_world_body(pose[6], pose[3], pose[4], pose[5]);
    const Eigen::Map<const Eigen::Vector3d> m_world(parameters[1]);
    const Eigen::Matrix3d R_body_world =
        q_world_body.toRotationMatrix().transpose();
    const Eigen::Vector3d m_body = R_body_world * (m_world - t_world_body);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = sqrt_info_ * (m_body - z_body_);
    if (jacobians == nullptr) return true;
    const Eigen::Matrix3d S_Rt = sqrt_info_ * R_body_world;
    if (jacobians[0] != nullptr) {
      const Eigen::Matrix3d J_phi = sqrt_info_ * internal::Hat(m_body);
      if (tangent) {
        Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>> J(
            jacobians[0]);
        J.leftCols<3>() = -sqrt_info_;
        J.rightCols<3>() = J_phi;
      } else {
        internal::PoseTangentToAmbient<3>(
            pose, Eigen::Matrix3d(-S_Rt), J_phi, jacobians[0]);
      }
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = S_Rt;
    }
    return true;
  }

 private:
  Eigen::Vector3d z_body_;
  Eigen::Matrix3d sqrt_info_;
};

}  // namespace

ceres::CostFunction* StaticPointFactor::Create(
    const Eigen::Vector3d& z_body, const Eigen::Matrix3d& sqrt_info) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(z_body, sqrt_info);
  return new StaticPointCost(z_body, sqrt_info);
}

ceres::CostFunction* StaticPointFactor::CreateAutoDiff(
    const Eigen::Vector3d& z_body, const Eigen::Matrix3d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<StaticPointFactor, 3, 7, 3>(
      new StaticPointFactor(z_body, sqrt_info));
}

}  // namespace dynojepp
