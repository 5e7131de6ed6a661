#include "dynojepp/geometry/se3_jacobians.h"

#include <cmath>

namespace dynojepp {

Matrix6d SE3RightJacobianInverse(const Vector6d& xi) {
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

Matrix6d SE3Adjoint(const SE3d& T) {
  const Eigen::Matrix3d R = T.rotation().toRotationMatrix();
  Matrix6d ad;
  ad.topLeftCorner<3, 3>() = R;
  ad.topRightCorner<3, 3>() = internal::Hat(T.translation()) * R;
  ad.bottomLeftCorner<3, 3>().setZero();
  ad.bottomRightCorner<3, 3>() = R;
  return ad;
}

}  // namespace dynojepp
