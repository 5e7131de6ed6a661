// A scripted controller that drives the ego along a fixed route with the
// objects' path follower (path_follower.h), reading the simulator's ground
// truth pose. It is blind to the dynamic objects: a test double and the
// reference for "what happens without avoidance", not a navigation method.
#ifndef DYNOJEPP_SIM_ROUTE_CONTROLLER_H_
#define DYNOJEPP_SIM_ROUTE_CONTROLLER_H_

#include <vector>

#include "dynojepp/sim/controller.h"
#include "dynojepp/sim/path_follower.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {
namespace sim {

class RouteController : public Controller {
 public:
  // route[0] should be the ego's start position. max_accel limits speed
  // changes (m/s^2).
  RouteController(const Simulator* simulator,
                  const std::vector<Waypoint>& route,
                  double speed,
                  double max_accel = 1.0);

  EgoCommand Compute(const Frame& frame) override;

 private:
  const Simulator* simulator_;
  PathFollower follower_;
};

// start, the scenario's ego_route, goal (the straight line if no route).
std::vector<Waypoint> ScenarioRoute(const Scenario& scenario);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_ROUTE_CONTROLLER_H_
