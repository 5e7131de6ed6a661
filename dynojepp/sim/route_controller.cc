#include "dynojepp/sim/route_controller.h"

namespace dynojepp {
namespace sim {
namespace {

ObjectSpec EgoSpec(const Simulator* simulator,
                   const std::vector<Waypoint>& route,
                   double speed,
                   double max_accel) {
  ObjectSpec spec;
  spec.radius = simulator->config().ego.radius;
  spec.speed = speed;
  spec.max_accel = max_accel;
  spec.max_yaw_rate = simulator->config().ego.max_yaw_rate;
  spec.waypoints = route;
  for (Waypoint& w : spec.waypoints) w.wait = 0.0;
  return spec;
}

}  // namespace

RouteController::RouteController(const Simulator* simulator,
                                 const std::vector<Waypoint>& route,
                                 double speed,
                                 double max_accel)
    : simulator_(simulator),
      follower_(EgoSpec(simulator, route, speed, max_accel)) {}

EgoCommand RouteController::Compute(const Frame& frame) {
  ObjectState state;
  state.pose = simulator_->ego_pose();
  state.twist = simulator_->ego_twist();
  const PathFollower::Guidance g = follower_.Update(state, frame.time);
  const Twist2 cmd = follower_.Track(state, g, simulator_->config().dt);
  return EgoCommand::Velocity(cmd.v, cmd.omega);
}

std::vector<Waypoint> ScenarioRoute(const Scenario& scenario) {
  const SimulatorConfig& c = scenario.config;
  std::vector<Waypoint> route;
  route.push_back({c.ego_start.x, c.ego_start.y, 0.0});
  for (const Waypoint& w : scenario.ego_route) route.push_back(w);
  route.push_back({c.ego_goal.x, c.ego_goal.y, 0.0});
  return route;
}

}  // namespace sim
}  // namespace dynojepp
