#include "dynojepp/prediction/planar_motion_manifold.h"

#include <cmath>

#include "Eigen/Geometry"

namespace dynojepp {

namespace {

using Quaternion = Eigen::Quaterniond;

// Layout [tx, ty, tz, qx, qy, qz, qw].
Quaternion ToQuaternion(const double* x) {
  return Quaternion(x[6], x[3], x[4], x[5]);
}

}  // namespace

bool PlanarMotionManifold::Plus(const double* x,
                                const double* delta,
                                double* x_plus_delta) const {
  const Quaternion rz(Eigen::AngleAxisd(delta[2], Eigen::Vector3d::UnitZ()));
  const Quaternion q = (rz * ToQuaternion(x)).normalized();
  x_plus_delta[0] = x[0] + delta[0];
  x_plus_delta[1] = x[1] + delta[1];
  x_plus_delta[2] = x[2];
  x_plus_delta[3] = q.x();
  x_plus_delta[4] = q.y();
  x_plus_delta[5] = q.z();
  x_plus_delta[6] = q.w();
  return true;
}

bool PlanarMotionManifold::PlusJacobian(const double* x,
                                        double* jacobian) const {
  // 7 x 3, row-major. d q / d dtheta at 0 = 0.5 * (0, 0, 1, 0) (x) q.
  for (int i = 0; i < 21; ++i) jacobian[i] = 0.0;
  jacobian[0 * 3 + 0] = 1.0;
  jacobian[1 * 3 + 1] = 1.0;
  const double qx = x[3], qy = x[4], qz = x[5], qw = x[6];
  jacobian[3 * 3 + 2] = -0.5 * qy;
  jacobian[4 * 3 + 2] = 0.5 * qx;
  jacobian[5 * 3 + 2] = 0.5 * qw;
  jacobian[6 * 3 + 2] = -0.5 * qz;
  return true;
}

bool PlanarMotionManifold::Minus(const double* y,
                                 const double* x,
                                 double* y_minus_x) const {
  const Quaternion d = ToQuaternion(y) * ToQuaternion(x).conjugate();
  y_minus_x[0] = y[0] - x[0];
  y_minus_x[1] = y[1] - x[1];
  // The angle of d about z (d is a z rotation when y = Plus(x, delta)); the
  // sign of w picks the shorter rotation.
  const double s = d.w() < 0.0 ? -1.0 : 1.0;
  y_minus_x[2] = 2.0 * std::atan2(s * d.z(), s * d.w());
  return true;
}

bool PlanarMotionManifold::MinusJacobian(const double* x,
                                         double* jacobian) const {
  // 3 x 7, row-major; the pseudo-inverse of PlusJacobian (|q| = 1).
  for (int i = 0; i < 21; ++i) jacobian[i] = 0.0;
  jacobian[0 * 7 + 0] = 1.0;
  jacobian[1 * 7 + 1] = 1.0;
  const double qx = x[3], qy = x[4], qz = x[5], qw = x[6];
  jacobian[2 * 7 + 3] = -2.0 * qy;
  jacobian[2 * 7 + 4] = 2.0 * qx;
  jacobian[2 * 7 + 5] = 2.0 * qw;
  jacobian[2 * 7 + 6] = -2.0 * qz;
  return true;
}

PlanarMotionManifold* SharedPlanarMotionManifold() {
  static PlanarMotionManifold manifold;
  return &manifold;
}

}  // namespace dynojepp
