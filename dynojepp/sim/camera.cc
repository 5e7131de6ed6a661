#include "dynojepp/sim/camera.h"

#include <cmath>

#include "Eigen/Geometry"

namespace dynojepp {
namespace sim {

bool CameraModel::InFrustum(const Eigen::Vector3d& p_camera) const {
  const double z = p_camera.z();
  if (!(z >= min_depth && z <= max_depth)) return false;
  return std::abs(std::atan2(p_camera.x(), z)) <= 0.5 * horizontal_fov &&
         std::abs(std::atan2(p_camera.y(), z)) <= 0.5 * vertical_fov;
}

SE3d CameraModel::MountedCamera(const Eigen::Vector3d& p_body, double tilt) {
  // Columns: the optical axes x (right), y (down), z (forward) in the body
  // frame of a level camera.
  Eigen::Matrix3d R_body_optical;
  R_body_optical << 0, 0, 1,  //
      -1, 0, 0,               //
      0, -1, 0;
  // Pitching down is a positive rotation about the body y axis (left).
  const Eigen::Matrix3d R_tilt =
      Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Quaterniond q(R_tilt * R_body_optical);
  q.normalize();
  return SE3d(q, p_body);
}

Eigen::Vector3d AddDepthNoise(const Eigen::Vector3d& p_camera,
                              double depth_sigma,
                              std::mt19937* rng) {
  if (depth_sigma <= 0.0) return p_camera;
  std::normal_distribution<double> noise(0.0, depth_sigma);
  const double z = p_camera.z();
  double z_meas = z + noise(*rng);
  while (z_meas <= 0.0) z_meas = z + noise(*rng);
  return p_camera * (z_meas / z);
}

}  // namespace sim
}  // namespace dynojepp
