#include "dynojepp/geometry/se3_manifold.h"

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {
namespace {

// Q_L(q) restricted to the vector part: d(q * [phi/2, 1]) / d phi at phi = 0,
// in (x, y, z, w) order.
Eigen::Matrix<double, 4, 3> HalfLeftQuaternionMatrix(const double* q_xyzw) {
  const double x = q_xyzw[0], y = q_xyzw[1], z = q_xyzw[2], w = q_xyzw[3];
  Eigen::Matrix<double, 4, 3> m;
  // q * (dx, dy, dz, 0): rows give the (x, y, z, w) components.
  m << w, -z, y,  //
      z, w, -x,   //
      -y, x, w,   //
      -x, -y, -z;
  return 0.5 * m;
}

}  // namespace

bool SE3Manifold::Plus(const double* x,
                       const double* delta,
                       double* x_plus_delta) const {
  const SE3d pose = SE3d::FromArray(x);
  const Vector6d xi = Eigen::Map<const Vector6d>(delta);
  SE3d result = pose * SE3d::Exp(xi);
  result.rotation().normalize();
  result.ToArray(x_plus_delta);
  return true;
}

bool SE3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  // d(T * Exp(xi)) / d xi at xi = 0: the translation moves by R * rho (V(0) =
  // I and d(V(phi) rho)/d phi vanishes at rho = 0); the quaternion by
  // q * [phi / 2, 1].
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  const SE3d pose = SE3d::FromArray(x);
  J.block<3, 3>(0, 0) = pose.rotation().toRotationMatrix();
  J.block<4, 3>(3, 3) = HalfLeftQuaternionMatrix(x + 3);
  return true;
}

bool SE3Manifold::Minus(const double* y,
                        const double* x,
                        double* y_minus_x) const {
  const SE3d a = SE3d::FromArray(x);
  const SE3d b = SE3d::FromArray(y);
  Eigen::Map<Vector6d> result(y_minus_x);
  result = (a.inverse() * b).Log();
  return true;
}

bool SE3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  // d Log(A^{-1} B) / d B at B = A: the left inverse of PlusJacobian. For a
  // unit quaternion, (Q/2)^T (Q/2) = I/4, hence the factor 4 on the transpose.
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  const SE3d pose = SE3d::FromArray(x);
  J.block<3, 3>(0, 0) = pose.rotation().toRotationMatrix().transpose();
  J.block<3, 4>(3, 3) = 4.0 * HalfLeftQuaternionMatrix(x + 3).transpose();
  return true;
}

SE3Manifold* SharedSE3Manifold() {
  static SE3Manifold* const manifold = new SE3Manifold;
  return manifold;
}

}  // namespace dynojepp
