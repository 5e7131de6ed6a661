// Dynamic objects of the simulator: differential-drive robots with a
// cylindrical body (radius, height) that follow predefined waypoint paths
// (paper Sec. VII-B) or react to the ego robot (Sec. VII-C).
//
// The object frame is at the body's centre (x, y, height / 2), x along the
// heading, z up: the object's CoM, as the estimator assumes (DESIGN §3).
#ifndef DYNOJEPP_SIM_DYNAMIC_OBJECT_H_
#define DYNOJEPP_SIM_DYNAMIC_OBJECT_H_

#include <limits>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/sim/diff_drive.h"

namespace dynojepp {
namespace sim {

enum class ObjectBehaviour {
  kPath,      // follows its waypoints regardless of the ego robot
  kReactive,  // follows its waypoints and avoids the ego (social force)
};

struct Waypoint {
  double x = 0.0;
  double y = 0.0;
  double wait = 0.0;  // seconds to stand still on reaching it
};

struct ObjectSpec {
  int id = 0;
  double radius = 0.3;              // m
  double height = 0.6;              // m
  double speed = 0.8;               // m/s, cruise speed
  double max_accel = 1.0;           // m/s^2, for speeding up and braking
  double max_yaw_rate = 1.5;        // rad/s
  double start_delay = 0.0;         // s standing at the first waypoint
  std::vector<Waypoint> waypoints;  // the first is the start position
  ObjectBehaviour behaviour = ObjectBehaviour::kPath;
  // Initial heading; NaN means "towards the second waypoint".
  double heading = std::numeric_limits<double>::quiet_NaN();
  // Reactive behaviour: the ego is sensed within this range (360 degrees,
  // with line of sight against the map, like the paper's LiDAR).
  double sensing_range = 4.0;
  // Body points measured by the camera: rings x points per ring.
  int point_rings = 3;
  int points_per_ring = 12;
};

struct ObjectState {
  PlanarPose pose;
  Twist2 twist;
};

// Points fixed on the body surface, in the object frame (see file comment):
// point_rings rings at evenly spread heights within the middle 80 % of the
// body, points_per_ring at equal angles (odd rings offset by half a step).
std::vector<Eigen::Vector3d> ObjectBodyPoints(const ObjectSpec& spec);

// The object frame -> world transform of an object with planar pose `pose`.
SE3d ObjectPose(const ObjectSpec& spec, const PlanarPose& pose);

// The initial state: at the first waypoint, at rest, facing the second one
// (or spec.heading).
ObjectState InitialObjectState(const ObjectSpec& spec);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_DYNAMIC_OBJECT_H_
