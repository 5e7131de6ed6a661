// The RGB-D camera model of the simulator: an Intel RealSense D435-like depth
// camera (paper Sec. VII-A) producing 3D points in its optical frame
// (z forward, x right, y down).
//
// A point is inside the frustum when its depth z lies in [min_depth,
// max_depth] and its horizontal and vertical angles atan(x/z), atan(y/z) lie
// within half the fields of view. The measurement noise is the paper's
// per-pixel depth noise: the depth z gets N(0, depth_sigma^2) and the point
// moves along its pixel ray, z_meas = p (z + n) / z (draws that would put the
// point behind the camera are redrawn).
#ifndef DYNOJEPP_SIM_CAMERA_H_
#define DYNOJEPP_SIM_CAMERA_H_

#include <random>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {
namespace sim {

struct CameraModel {
  double horizontal_fov = 87.0 * M_PI / 180.0;  // rad, full angle
  double vertical_fov = 58.0 * M_PI / 180.0;    // rad, full angle
  double min_depth = 0.3;                       // m
  double max_depth = 10.0;                      // m
  double depth_sigma = 0.1;                     // m, per-pixel depth noise
  // Optical frame -> robot body frame (body x forward, z up).
  SE3d T_body_camera = MountedCamera(Eigen::Vector3d(0.1, 0.0, 0.5), 0.0);

  bool InFrustum(const Eigen::Vector3d& p_camera) const;

  // T_body_camera of a forward-looking camera at position p_body, pitched
  // down by `tilt` radians (0 = optical axis along body x).
  static SE3d MountedCamera(const Eigen::Vector3d& p_body, double tilt);
};

// The noisy measurement of a true point p_camera (see the file comment).
Eigen::Vector3d AddDepthNoise(const Eigen::Vector3d& p_camera,
                              double depth_sigma,
                              std::mt19937* rng);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_CAMERA_H_
