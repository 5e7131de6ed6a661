// Pinhole intrinsics of a registered RGB-D camera and the depth encoding of
// its 16-bit depth images.
#ifndef DYNOJEPP_FRONTEND_PINHOLE_CAMERA_H_
#define DYNOJEPP_FRONTEND_PINHOLE_CAMERA_H_

#include <cmath>

#include "Eigen/Core"

namespace dynojepp {

struct PinholeCamera {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  // Raw units per metre of a CV_16UC1 depth image (1000 for millimetres as
  // in the Oxford Multimotion Dataset / VDO-SLAM's omd.yaml "DepthMapFactor",
  // 5000 for TUM). Float depth images are always in metres and ignore it.
  double depth_scale = 1000.0;

  // The point at depth z (metres along the optical axis) seen at pixel
  // (u, v): the inverse of Project.
  Eigen::Vector3d BackProject(double u, double v, double z) const {
    return Eigen::Vector3d((u - cx) / fx * z, (v - cy) / fy * z, z);
  }
  Eigen::Vector2d Project(const Eigen::Vector3d& p) const {
    return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
  }
  bool IsValid() const {
    return std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) &&
           std::isfinite(cy) && std::isfinite(depth_scale) && fx > 0.0 &&
           fy > 0.0 && depth_scale > 0.0;
  }
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FRONTEND_PINHOLE_CAMERA_H_
