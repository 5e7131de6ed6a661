// The interface between the simulator and whatever drives the ego robot (the
// joint DynoJEPP step, a baseline, a test double), and the episode loop.
#ifndef DYNOJEPP_SIM_CONTROLLER_H_
#define DYNOJEPP_SIM_CONTROLLER_H_

#include "dynojepp/sim/ego_command.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {
namespace sim {

class Controller {
 public:
  virtual ~Controller() = default;
  // Called once per frame, in order k = 0, 1, ...; the command is executed
  // over the step k -> k+1.
  virtual EgoCommand Compute(const Frame& frame) = 0;
};

// Runs until the episode ends (goal, collision or max_steps) and returns the
// summary.
EpisodeSummary RunEpisode(Simulator* simulator, Controller* controller);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_CONTROLLER_H_
