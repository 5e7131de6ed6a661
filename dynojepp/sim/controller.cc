#include "dynojepp/sim/controller.h"

namespace dynojepp {
namespace sim {

EpisodeSummary RunEpisode(Simulator* simulator, Controller* controller) {
  while (simulator->status() == EpisodeStatus::kRunning) {
    simulator->Step(controller->Compute(simulator->frame()));
  }
  return simulator->summary();
}

}  // namespace sim
}  // namespace dynojepp
