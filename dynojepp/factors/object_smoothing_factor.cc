#include "dynojepp/factors/object_smoothing_factor.h"

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/factors/tangent_cost_function.h"
#include "dynojepp/geometry/se3_jacobians.h"

namespace dynojepp {
namespace {

// The factor with the analytic Jacobians of the header comment.
class ObjectSmoothingCost final
    : public TangentSizedCostFunction<ObjectSmoothingCost, 6, 7, 7, 7> {
 public:
  ObjectSmoothingCost(const SE3d& L_e, const Matrix6d& sqrt_info)
      : L_e_(L_e),
        sqrt_info_(sqrt_info),
        Ad_Le_inv_(SE3Adjoint(L_e.inverse())) {}

  int TangentSize(int) const override { return 6; }

 private:
  friend TangentSizedCostFunction<ObjectSmoothingCost, 6, 7, 7, 7>;

  // The residual and the Jacobians of the header comment, in the motions'
  // tangent spaces (tangent) or those times SE3Manifold::MinusJacobian
  // (ambient, for Ceres).
  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool tangent) const {
    SE3d D_k1, D_k;
    ObjectIncrements(
        parameters[0], parameters[1], parameters[2], L_e_, &D_k1, &D_k);
    const SE3d E = D_k1.inverse() * D_k;
    const Vector6d xi = E.Log();
    Eigen::Map<Vector6d> r(residuals);
    r = sqrt_info_ * xi;
    if (jacobians == nullptr) return true;
    const Matrix6d J0 = sqrt_info_ * SE3RightJacobianInverse(xi);
    const Matrix6d Ad_Dk_inv = SE3Adjoint(D_k.inverse());
    Matrix6d J[3];
    if (jacobians[0] != nullptr) J[0] = J0 * Ad_Dk_inv * Ad_Le_inv_;
    if (jacobians[1] != nullptr)
      J[1] = -(J0 * (SE3Adjoint(E.inverse()) + Ad_Dk_inv)) * Ad_Le_inv_;
    if (jacobians[2] != nullptr) J[2] = J0 * Ad_Le_inv_;
    for (int i = 0; i < 3; ++i) {
      if (jacobians[i] != nullptr)
        internal::WritePoseJacobian<6>(
            parameters[i], J[i], tangent, jacobians[i]);
    }
    return true;
  }

 private:
  SE3d L_e_;
  Matrix6d sqrt_info_;
  Matrix6d Ad_Le_inv_;
};

}  // namespace

ceres::CostFunction* ObjectSmoothingFactor::Create(const SE3d& L_e,
                                                   const Matrix6d& sqrt_info) {
  if (!UseAnalyticJacobians()) return CreateAutoDiff(L_e, sqrt_info);
  return new ObjectSmoothingCost(L_e, sqrt_info);
}

ceres::CostFunction* ObjectSmoothingFactor::CreateAutoDiff(
    const SE3d& L_e, const Matrix6d& sqrt_info) {
  return new ceres::AutoDiffCostFunction<ObjectSmoothingFactor, 6, 7, 7, 7>(
      new ObjectSmoothingFactor(L_e, sqrt_info));
}

}  // namespace dynojepp
