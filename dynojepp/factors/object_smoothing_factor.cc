#include "dynojepp/factors/object_smoothing_factor.h"

#include "ceres/autodiff_cost_function.h"
#include "ceres/sized_cost_function.h"
#include "dynojepp/factors/jacobian_mode.h"

namespace dynojepp {
namespace {

// Ad_T = [[R, [t]x R], [0, R]] for the tangent order [rho; phi]:
// T Exp(xi) T^{-1} = Exp(Ad_T xi).
Matrix6d Adjoint(const SE3d& T) {
  const Eigen::Matrix3d R = T.rotation().toRotationMatrix();
  Matrix6d A;
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = internal::Hat(T.translation()) * R;
  A.bottomLeftCorner<3, 3>().setZero();
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

// The inverse right Jacobian of SE(3), d Log(E Exp(eps)) / d eps at eps = 0
// with xi = Log(E): J_r^{-1}(xi) = J_l^{-1}(-xi), and (Barfoot, State
// Estimation for Robotics, eqs. 7.85-7.95)
//   J_l^{-1}(rho, phi) = [[J^{-1}, -J^{-1} Q J^{-1}], [0, J^{-1}]],
//   J^{-1}(phi) = I - [phi]x / 2 + e [phi]x^2,
//   e = 1/theta^2 - cot(theta/2) / (2 theta),
//   Q = [rho]x / 2 + a (P R + R P + P R P)
//       + b (P P R + R P P - 3 P R P) + c (P R P P + P P R P),
// with P = [phi]x, R = [rho]x, theta = |phi|,
//   a = (theta - sin)/theta^3, b = (theta^2 + 2 cos - 2)/(2 theta^4),
//   c = (2 theta - 3 sin + theta cos)/(2 theta^5);
// Taylor series below kSmallAngleSquared (truncation < 1e-15 there, as in
// geometry/se3.h).
Matrix6d InverseRightJacobian(const Vector6d& xi) {
  const Eigen::Vector3d rho = -xi.head<3>();
  const Eigen::Vector3d phi = -xi.tail<3>();
  const double t2 = phi.squaredNorm();
  double a, b, c, e;
  if (t2 < internal::kSmallAngleSquared) {
    a = 1.0 / 6 - t2 * (1.0 / 120 - t2 * (1.0 / 5040 - t2 * (1.0 / 362880)));
    b = 1.0 / 24 - t2 * (1.0 / 720 - t2 * (1.0 / 40320 - t2 * (1.0 / 3628800)));
    c = 1.0 / 120 -
        t2 * (1.0 / 2520 - t2 * (1.0 / 120960 - t2 * (1.0 / 9979200)));
    e = 1.0 / 12 + t2 * (1.0 / 720 + t2 * (1.0 / 30240 + t2 * (1.0 / 1209600)));
  } else {
    const double theta = std::sqrt(t2);
    const double s = std::sin(theta), co = std::cos(theta);
    a = (theta - s) / (t2 * theta);
    b = (t2 + 2.0 * co - 2.0) / (2.0 * t2 * t2);
    c = (2.0 * theta - 3.0 * s + theta * co) / (2.0 * t2 * t2 * theta);
    const double half = 0.5 * theta;
    e = 1.0 / t2 - std::cos(half) / (2.0 * theta * std::sin(half));
  }
  const Eigen::Matrix3d P = internal::Hat(phi);
  const Eigen::Matrix3d R = internal::Hat(rho);
  const Eigen::Matrix3d PP = P * P;
  const Eigen::Matrix3d PR = P * R;
  const Eigen::Matrix3d RP = R * P;
  const Eigen::Matrix3d PRP = PR * P;
  const Eigen::Matrix3d Q = 0.5 * R + a * (PR + RP + PRP) +
                            b * (P * PR + RP * P - 3.0 * PRP) +
                            c * (PRP * P + P * PRP);
  const Eigen::Matrix3d Jinv = Eigen::Matrix3d::Identity() - 0.5 * P + e * PP;
  Matrix6d J;
  J.topLeftCorner<3, 3>() = Jinv;
  J.topRightCorner<3, 3>() = -Jinv * Q * Jinv;
  J.bottomLeftCorner<3, 3>().setZero();
  J.bottomRightCorner<3, 3>() = Jinv;
  return J;
}

// The factor with the analytic Jacobians of the header comment.
class ObjectSmoothingCost final : public ceres::SizedCostFunction<6, 7, 7, 7> {
 public:
  ObjectSmoothingCost(const SE3d& L_e, const Matrix6d& sqrt_info)
      : L_e_(L_e), sqrt_info_(sqrt_info), Ad_Le_inv_(Adjoint(L_e.inverse())) {}

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    SE3d D_k1, D_k;
    ObjectIncrements(
        parameters[0], parameters[1], parameters[2], L_e_, &D_k1, &D_k);
    const SE3d E = D_k1.inverse() * D_k;
    const Vector6d xi = E.Log();
    Eigen::Map<Vector6d> r(residuals);
    r = sqrt_info_ * xi;
    if (jacobians == nullptr) return true;
    const Matrix6d J0 = sqrt_info_ * InverseRightJacobian(xi);
    const Matrix6d Ad_Dk_inv = Adjoint(D_k.inverse());
    Matrix6d J[3];
    if (jacobians[0] != nullptr) J[0] = J0 * Ad_Dk_inv * Ad_Le_inv_;
    if (jacobians[1] != nullptr)
      J[1] = -(J0 * (Adjoint(E.inverse()) + Ad_Dk_inv)) * Ad_Le_inv_;
    if (jacobians[2] != nullptr) J[2] = J0 * Ad_Le_inv_;
    for (int i = 0; i < 3; ++i) {
      if (jacobians[i] == nullptr) continue;
      const double* h = parameters[i];
      const Eigen::Matrix3d R_H =
          Eigen::Quaterniond(h[6], h[3], h[4], h[5]).toRotationMatrix();
      internal::PoseTangentToAmbient<6>(
          h,
          Eigen::Matrix<double, 6, 3>(J[i].leftCols<3>() * R_H.transpose()),
          Eigen::Matrix<double, 6, 3>(J[i].rightCols<3>()),
          jacobians[i]);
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
