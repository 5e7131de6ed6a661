// Runs one scenario in the simulator with a scripted ego (the blind route
// follower, or standing still) and prints the episode summary, measurement
// counts and the simulator's own cost per step. A diagnostic for scenario
// authors; the DynoJEPP controller plugs into the same Controller interface.
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <string>

#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gflags/gflags.h"

DEFINE_string(scenario, "data/scenarios/exp03_head_on.yaml", "scenario file");
DEFINE_string(controller, "route", "route (blind route follower) or stand");
DEFINE_double(speed, 0.7, "route follower cruise speed (m/s)");

namespace {

class StandController : public dynojepp::sim::Controller {
 public:
  dynojepp::sim::EgoCommand Compute(const dynojepp::sim::Frame&) override {
    return dynojepp::sim::EgoCommand::Velocity(0.0, 0.0);
  }
};

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp::sim;
  dynojepp::OccupancyGrid map;
  Scenario scenario;
  try {
    scenario = LoadScenario(FLAGS_scenario, &map);
  } catch (const dynojepp::ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  Simulator sim(scenario.config, map);
  RouteController route(&sim, ScenarioRoute(scenario), FLAGS_speed);
  StandController stand;
  Controller* controller = FLAGS_controller == "stand"
                               ? static_cast<Controller*>(&stand)
                               : static_cast<Controller*>(&route);
  long static_points = 0;
  long object_points = 0;
  int gps = 0;
  std::map<int, std::pair<int, int>> seen;  // object id -> first frame, frames

  const auto t0 = std::chrono::steady_clock::now();
  while (sim.status() == EpisodeStatus::kRunning) {
    const Frame& f = sim.frame();
    static_points += static_cast<long>(f.static_points.size());
    object_points += static_cast<long>(f.object_points.size());
    gps += f.global_pose ? 1 : 0;
    std::set<int> ids;
    for (const auto& m : f.object_points) ids.insert(m.object_id);
    for (int id : ids) {
      auto it = seen.emplace(id, std::make_pair(f.k, 0)).first;
      ++it->second.second;
    }
    sim.Step(controller->Compute(f));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const EpisodeSummary& s = sim.summary();
  std::printf(
      "%s: %s after %d steps, path %.2f m, min object clearance %.3f m, "
      "min static clearance %.3f m%s\n",
      scenario.name.c_str(),
      ToString(s.status).c_str(),
      s.steps,
      s.path_length,
      s.min_object_clearance,
      s.min_static_clearance,
      s.colliding_object_id >= 0
          ? (" (object " + std::to_string(s.colliding_object_id) + ")").c_str()
          : "");
  std::printf(
      "  %zu landmarks; per frame %.1f static + %.1f object points; %d GPS "
      "fixes; %.3f ms per step (sensor + agents)\n",
      sim.sensor().landmarks().size(),
      static_cast<double>(static_points) / (s.steps + 1),
      static_cast<double>(object_points) / (s.steps + 1),
      gps,
      1e3 * seconds / std::max(1, s.steps));
  for (const auto& [id, first_count] : seen) {
    std::printf("  object %d: first seen at frame %d, seen in %d frames\n",
                id,
                first_count.first,
                first_count.second);
  }
  return 0;
}
