// One simulated dynamic object: its spec, state and the behaviour that
// chooses its command each step (path following, optionally with reactive
// avoidance of the ego), integrated with the exact diff-drive kinematics.
#ifndef DYNOJEPP_SIM_OBJECT_AGENT_H_
#define DYNOJEPP_SIM_OBJECT_AGENT_H_

#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/dynamic_object.h"
#include "dynojepp/sim/path_follower.h"
#include "dynojepp/sim/reactive_avoidance.h"

namespace dynojepp {
namespace sim {

class ObjectAgent {
 public:
  explicit ObjectAgent(
      const ObjectSpec& spec,
      const ReactiveAvoidanceParams& avoidance = ReactiveAvoidanceParams());

  // The command for the step starting at time t, given the ego's state.
  Twist2 ComputeCommand(double t,
                        double dt,
                        const EgoView& ego,
                        const OccupancyGrid& grid);

  // Holds `command` for dt (exact arc) and records it as the current twist.
  void Apply(const Twist2& command, double dt);

  const ObjectSpec& spec() const { return spec_; }
  const ObjectState& state() const { return state_; }
  bool finished() const { return follower_.finished(); }
  bool sensed_ego() const { return sensed_ego_; }

 private:
  ObjectSpec spec_;
  ReactiveAvoidanceParams avoidance_;
  PathFollower follower_;
  ObjectState state_;
  bool sensed_ego_ = false;
  int committed_side_ = 0;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_OBJECT_AGENT_H_
