// Planar poses for planning, and the SE(3) -> SE(2) map of paper Sec. V-D.
//
// A planar pose block holds kPlanarPoseSize = 3 doubles [x, y, theta]: the
// position on the ground plane and the heading of the body x axis, in the
// world frame (z up). theta is stored unwrapped (it is a plain Euclidean
// block); every residual that compares headings wraps the difference.
#ifndef DYNOJEPP_GEOMETRY_SE2_H_
#define DYNOJEPP_GEOMETRY_SE2_H_

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

constexpr int kPlanarPoseSize = 3;

using Vector3d = Eigen::Vector3d;

// Wraps an angle to (-pi, pi]. Works on doubles and Jets (the derivative of a
// wrap is 1 almost everywhere).
template <typename T>
T WrapAngle(const T& angle) {
  using internal::atan2;
  using internal::cos;
  using internal::sin;
  return atan2(sin(angle), cos(angle));
}

// Yaw of a rotation: the heading of the body x axis projected onto the ground
// plane (z-y-x Euler yaw).
template <typename T>
T YawOf(const Eigen::Quaternion<T>& q) {
  using internal::atan2;
  const T& x = q.x();
  const T& y = q.y();
  const T& z = q.z();
  const T& w = q.w();
  return atan2(T(2) * (w * z + x * y), T(1) - T(2) * (y * y + z * z));
}

// The SE(3) -> SE(2) map x_k = (x, y, theta) of a body-to-world pose.
template <typename T>
Eigen::Matrix<T, 3, 1> ToPlanar(const SE3<T>& T_world_body) {
  return Eigen::Matrix<T, 3, 1>(T_world_body.translation().x(),
                                T_world_body.translation().y(),
                                YawOf(T_world_body.rotation()));
}

// The body-to-world pose of a body on the ground plane (z = 0) with heading
// theta, the inverse of ToPlanar for planar poses.
template <typename T>
SE3<T> FromPlanar(const T& x, const T& y, const T& theta) {
  using internal::cos;
  using internal::sin;
  const T half = theta / T(2);
  return SE3<T>(Eigen::Quaternion<T>(cos(half), T(0), T(0), sin(half)),
                Eigen::Matrix<T, 3, 1>(x, y, T(0)));
}

}  // namespace dynojepp

#endif  // DYNOJEPP_GEOMETRY_SE2_H_
