#include "dynojepp/sim/dynamic_object.h"

#include <cmath>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {

std::vector<Eigen::Vector3d> ObjectBodyPoints(const ObjectSpec& spec) {
  std::vector<Eigen::Vector3d> points;
  const int rings = std::max(0, spec.point_rings);
  const int per_ring = std::max(0, spec.points_per_ring);
  for (int i = 0; i < rings; ++i) {
    const double z = spec.height * 0.8 * ((i + 0.5) / rings - 0.5);
    const double offset = (i % 2 == 1) ? 0.5 : 0.0;
    for (int j = 0; j < per_ring; ++j) {
      const double phi = 2.0 * M_PI * (j + offset) / per_ring;
      points.emplace_back(
          spec.radius * std::cos(phi), spec.radius * std::sin(phi), z);
    }
  }
  return points;
}

SE3d ObjectPose(const ObjectSpec& spec, const PlanarPose& pose) {
  SE3d T = FromPlanar(pose.x, pose.y, pose.theta);
  T.translation().z() = 0.5 * spec.height;
  return T;
}

ObjectState InitialObjectState(const ObjectSpec& spec) {
  ObjectState state;
  if (spec.waypoints.empty()) return state;
  state.pose.x = spec.waypoints[0].x;
  state.pose.y = spec.waypoints[0].y;
  if (!std::isnan(spec.heading)) {
    state.pose.theta = WrapAngle(spec.heading);
  } else if (spec.waypoints.size() > 1) {
    state.pose.theta = std::atan2(spec.waypoints[1].y - spec.waypoints[0].y,
                                  spec.waypoints[1].x - spec.waypoints[0].x);
  }
  return state;
}

}  // namespace sim
}  // namespace dynojepp
