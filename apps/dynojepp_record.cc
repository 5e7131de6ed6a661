// Records a simulator run as a measurement dataset: a scenario driven by the
// blind route follower (or standing still), every frame and the ground truth
// written into --out (io/dataset_recorder.h).
#include <cstdio>
#include <exception>

#include "dynojepp/io/dataset_recorder.h"
#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/scenario.h"
#include "gflags/gflags.h"

DEFINE_string(scenario, "data/scenarios/exp03_head_on.yaml", "scenario file");
DEFINE_string(out, "", "dataset directory to write (required)");
DEFINE_string(controller, "route", "route (blind route follower) or stand");
DEFINE_double(speed, 0.7, "route follower cruise speed (m/s)");

int main(int argc, char** argv) {
  gflags::SetUsageMessage("dynojepp_record --scenario FILE --out DIR");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp::sim;
  if (FLAGS_out.empty()) {
    std::fprintf(stderr, "--out is required\n");
    return 2;
  }
  try {
    dynojepp::OccupancyGrid map;
    const Scenario scenario = LoadScenario(FLAGS_scenario, &map);
    Simulator sim(scenario.config, map);
    RouteController route(&sim, ScenarioRoute(scenario), FLAGS_speed);
    dynojepp::DatasetRecorder recorder(
        &sim,
        FLAGS_controller == "stand" ? nullptr : &route,
        dynojepp::RecorderOptionsFor(scenario));
    const EpisodeSummary s = RunEpisode(&sim, &recorder);
    recorder.Save(FLAGS_out);
    std::printf("%s: %s after %d steps; recorded %d frames into %s\n",
                scenario.name.c_str(),
                ToString(s.status).c_str(),
                s.steps,
                recorder.frames(),
                FLAGS_out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
