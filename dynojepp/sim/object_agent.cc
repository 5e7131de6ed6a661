#include "dynojepp/sim/object_agent.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {

ObjectAgent::ObjectAgent(const ObjectSpec& spec,
                         const ReactiveAvoidanceParams& avoidance)
    : spec_(spec),
      avoidance_(avoidance),
      follower_(spec),
      state_(InitialObjectState(spec)) {}

Twist2 ObjectAgent::ComputeCommand(double t,
                                   double dt,
                                   const EgoView& ego,
                                   const OccupancyGrid& grid) {
  const PathFollower::Guidance guidance = follower_.Update(state_, t);
  sensed_ego_ = false;
  if (spec_.behaviour != ObjectBehaviour::kReactive || guidance.standing) {
    return follower_.Track(state_, guidance, dt);
  }
  AgentView agent;
  agent.position = Eigen::Vector2d(state_.pose.x, state_.pose.y);
  agent.radius = spec_.radius;
  agent.max_speed = spec_.speed;
  agent.sensing_range = spec_.sensing_range;
  const Eigen::Vector2d to_carrot = guidance.carrot - agent.position;
  if (to_carrot.norm() > 1e-9) {
    agent.desired_velocity = guidance.v_ref * to_carrot / to_carrot.norm();
  }
  agent.committed_side = committed_side_;
  const Avoidance avoidance = AvoidingVelocity(agent, ego, grid, avoidance_);
  sensed_ego_ = avoidance.sensed;
  committed_side_ = avoidance.sensed ? avoidance.side : 0;
  if (!sensed_ego_) return follower_.Track(state_, guidance, dt);
  const Eigen::Vector2d& u = avoidance.velocity;
  // Track the avoiding velocity with the follower's heading and speed laws:
  // a carrot one lookahead along u at speed |u|.
  PathFollower::Guidance avoid;
  const double speed = u.norm();
  if (speed < 1e-6) {
    avoid.standing = true;
  } else {
    avoid.carrot = agent.position + u / speed;
    avoid.v_ref = speed;
  }
  return follower_.Track(state_, avoid, dt);
}

void ObjectAgent::Apply(const Twist2& command, double dt) {
  state_.pose = IntegrateDiffDrive(state_.pose, command, dt);
  state_.twist = command;
}

}  // namespace sim
}  // namespace dynojepp
