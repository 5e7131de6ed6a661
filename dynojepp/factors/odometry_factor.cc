#include "dynojepp/factors/odometry_factor.h"

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/factors/tangent_cost_function.h"
#include "dynojepp/geometry/se3_jacobians.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class OdometryCost final
    : public TangentSizedCostFunction<OdometryCost, 6, 7, 7> {
 public:
  explicit OdometryCost(const OdometryFactor& f) : f_(f) {}

  int TangentSize(int) const override { return 6; }

 private:
  friend TangentSizedCostFunction<OdometryCost, 6, 7, 7>;

  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool tangent) const {
    const SE3d X_prev = SE3d::FromArray(parameters[0]);
    const SE3d X = SE3d::FromArray(parameters[1]);
    const SE3d relative = X_prev.inverse() * X;
    const Vector6d xi = (f_.Z_inv() * relative).Log();
    Eigen::Map<Vector6d> r(residuals);
    r = f_.sqrt_info() * xi;
    if (jacobians == nullptr) return true;
    Matrix6d J[2];
    J[1] = f_.sqrt_info() * SE3RightJacobianInverse(xi);
    if (jacobians[0] != nullptr) J[0] = -J[1] * SE3Adjoint(relative.inverse());
    for (int i = 0; i < 2; ++i) {
      if (jacobians[i] != nullptr)
        internal::WritePoseJacobian<6>(
            parameters[i], J[i], tangent, jacobians[i]);
    }
    return true;
  }

  OdometryFactor f_;
};

}  // namespace

ceres::CostFunction* OdometryFactor::Create(const SE3d& Z,
                                            const Matrix6d& sqrt_info) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(Z, sqrt_info);
  return new OdometryCost(OdometryFactor(Z, sqrt_info));
}

ceres::CostFunction* OdometryFactor::CreateAutoDiff(const SE3d& Z,
                                                    const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<OdometryFactor, 6, 7, 7>(
      new OdometryFactor(Z, sqrt_info));
}

}  // namespace dynojepp
