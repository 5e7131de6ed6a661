// Which Jacobians the hot estimation factors' Create() returns
// (issue #8): the analytic cost functions (default) or the autodiff
// reference of the same templated functor. Process-wide; meant for
// benchmarks that measure what the analytic Jacobians buy
// (dynojepp_bench --autodiff) and for tests. Both give the same residuals
// and, in the tangent space of the pose blocks, the same Jacobians (to
// round-off; test/factors/analytic_jacobian_test.cc).
#ifndef DYNOJEPP_FACTORS_JACOBIAN_MODE_H_
#define DYNOJEPP_FACTORS_JACOBIAN_MODE_H_

#include "Eigen/Core"
#include "Eigen/Geometry"

namespace dynojepp {

void SetUseAnalyticJacobians(bool analytic);
bool UseAnalyticJacobians();

namespace internal {

// The ambient (7-column) Jacobian of a residual with respect to a pose block
// [tx ty tz qx qy qz qw] whose tangent-space Jacobian (right perturbation,
// [rho; phi], geometry/se3_manifold.h) is [J_rho J_phi]: J_rho R^T for the
// translation and J_phi 4 (Q/2)^T for the quaternion, (Q/2) = d(q *
// [phi/2, 1]) / d phi. That is J_tangent * SE3Manifold::MinusJacobian, so
// J_ambient * PlusJacobian = J_tangent for a unit quaternion, which is all
// Ceres uses. Output row-major, rows x 7.
template <int Rows>
void PoseTangentToAmbient(const double* pose,
                          const Eigen::Matrix<double, Rows, 3>& J_rho_R,
                          const Eigen::Matrix<double, Rows, 3>& J_phi,
                          double* jacobian) {
  const double x = pose[3], y = pose[4], z = pose[5], w = pose[6];
  // 4 (Q/2)^T = 2 Q^T, columns in (x, y, z, w) order.
  Eigen::Matrix<double, 3, 4> Qt2;
  Qt2 << w, z, -y, -x,  //
      -z, w, x, -y,     //
      y, -x, w, -z;
  Qt2 *= 2.0;
  Eigen::Map<Eigen::Matrix<double, Rows, 7, Eigen::RowMajor>> J(jacobian);
  J.template leftCols<3>() = J_rho_R;
  J.template rightCols<4>() = J_phi * Qt2;
}

// A pose block's Jacobian J (Rows x 6, in its tangent space [rho; phi])
// written as it is (tangent: Rows x 6, row-major) or in the ambient form of
// PoseTangentToAmbient (Rows x 7).
template <int Rows>
void WritePoseJacobian(const double* pose,
                       const Eigen::Matrix<double, Rows, 6>& J,
                       bool tangent,
                       double* jacobian) {
  if (tangent) {
    Eigen::Map<Eigen::Matrix<double, Rows, 6, Eigen::RowMajor>> out(jacobian);
    out = J;
    return;
  }
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]).toRotationMatrix();
  PoseTangentToAmbient<Rows>(
      pose,
      Eigen::Matrix<double, Rows, 3>(J.template leftCols<3>() * R.transpose()),
      Eigen::Matrix<double, Rows, 3>(J.template rightCols<3>()),
      jacobian);
}

}  // namespace internal
}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_JACOBIAN_MODE_H_
