#include "dynojepp/sim/rgbd_sensor.h"

#include <utility>

#include "dynojepp/sim/ray_cast.h"

namespace dynojepp {
namespace sim {

RgbdSensor::RgbdSensor(const CameraModel& camera,
                       const OccupancyGrid* grid,
                       std::vector<StaticLandmark> landmarks)
    : camera_(camera), grid_(grid), landmarks_(std::move(landmarks)) {}

bool RgbdSensor::IsVisible(const SE3d& T_world_camera,
                           const Eigen::Vector3d& p_world,
                           const std::vector<SensedObject>& objects) const {
  const Eigen::Vector3d p_camera = T_world_camera.inverse() * p_world;
  if (!camera_.InFrustum(p_camera)) return false;
  const Eigen::Vector3d& c = T_world_camera.translation();
  if (SegmentBlockedByMap(
          *grid_, c.head<2>(), p_world.head<2>(), kVisibilityMargin)) {
    return false;
  }
  for (const SensedObject& o : objects) {
    const Eigen::Vector3d& centre = o.T_world_object.translation();
    const double z0 = centre.z() - 0.5 * o.height;
    if (SegmentHitsCylinder(c,
                            p_world,
                            centre.head<2>(),
                            o.radius,
                            z0,
                            z0 + o.height,
                            kVisibilityMargin)) {
      return false;
    }
  }
  return true;
}

void RgbdSensor::Measure(const SE3d& T_world_body,
                         const std::vector<SensedObject>& objects,
                         std::mt19937* rng,
                         Frame* frame) const {
  const SE3d T_world_camera = T_world_body * camera_.T_body_camera;
  const SE3d T_camera_world = T_world_camera.inverse();
  for (const StaticLandmark& lm : landmarks_) {
    if (!IsVisible(T_world_camera, lm.p_world, objects)) continue;
    StaticPointMeasurement m;
    m.track_id = lm.track_id;
    m.p_camera =
        AddDepthNoise(T_camera_world * lm.p_world, camera_.depth_sigma, rng);
    frame->static_points.push_back(m);
  }
  for (const SensedObject& o : objects) {
    if (o.points_object == nullptr) continue;
    for (size_t i = 0; i < o.points_object->size(); ++i) {
      const Eigen::Vector3d p_world = o.T_world_object * (*o.points_object)[i];
      if (!IsVisible(T_world_camera, p_world, objects)) continue;
      ObjectPointMeasurement m;
      m.object_id = o.object_id;
      m.track_id = o.first_track_id + static_cast<int>(i);
      m.p_camera =
          AddDepthNoise(T_camera_world * p_world, camera_.depth_sigma, rng);
      frame->object_points.push_back(m);
    }
  }
}

}  // namespace sim
}  // namespace dynojepp
