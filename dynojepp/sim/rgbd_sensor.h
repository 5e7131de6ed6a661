// The simulated RGB-D camera: which static landmarks and object points it
// sees from a pose, and their noisy 3D measurements.
//
// A point is visible when (1) it lies in the camera frustum (CameraModel),
// (2) the 2D segment camera -> point does not cross an occupied or out-of-map
// cell (walls and shelves are infinitely tall; ray_cast.h), and (3) the 3D
// segment does not pass through any object's cylinder, the point's own object
// included (self-occlusion: only the side facing the camera is seen). The
// segment is shortened by kVisibilityMargin so that a point on a face is seen
// from the face's side.
#ifndef DYNOJEPP_SIM_RGBD_SENSOR_H_
#define DYNOJEPP_SIM_RGBD_SENSOR_H_

#include <random>
#include <vector>

#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/camera.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/static_landmarks.h"

namespace dynojepp {
namespace sim {

constexpr double kVisibilityMargin = 1e-6;  // m

// An object as the camera sees it: a vertical cylinder with body points.
struct SensedObject {
  int object_id = 0;
  SE3d T_world_object;  // frame at the cylinder's centre
  double radius = 0.3;
  double height = 0.6;
  const std::vector<Eigen::Vector3d>* points_object = nullptr;
  int first_track_id = 0;  // track id of points_object[0]; consecutive
};

class RgbdSensor {
 public:
  RgbdSensor(const CameraModel& camera,
             const OccupancyGrid* grid,
             std::vector<StaticLandmark> landmarks);

  // Noise-free visibility of a world point from the camera at T_world_camera.
  bool IsVisible(const SE3d& T_world_camera,
                 const Eigen::Vector3d& p_world,
                 const std::vector<SensedObject>& objects) const;

  // Appends the noisy measurements of every visible static landmark (in
  // track-id order) and object point (object by object, point by point) seen
  // from the body pose T_world_body to frame. Draws from rng once per
  // measured point, in that order.
  void Measure(const SE3d& T_world_body,
               const std::vector<SensedObject>& objects,
               std::mt19937* rng,
               Frame* frame) const;

  const CameraModel& camera() const { return camera_; }
  const std::vector<StaticLandmark>& landmarks() const { return landmarks_; }

 private:
  CameraModel camera_;
  const OccupancyGrid* grid_;
  std::vector<StaticLandmark> landmarks_;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_RGBD_SENSOR_H_
