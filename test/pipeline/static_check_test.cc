// The joint step's static plan check (DynoJeppConfig::static_footprint_check):
// an executed plan keeps the ESDF at or above the robot's footprint
// clearance (planning/mpc_planner.h FootprintClearance) plus
// static_collision_margin; a plan below it is re-solved with stiffer static
// (and dynamic) factors, and the step brakes if it still fails. To get plans
// that cut a corner, the planner is made blind to the map
// (static_obstacle_weight = 0); the check does not depend on the planner's
// weights. Closed loop in the simulator (exp03's sensors) through an
// L-shaped corridor 1 m wide (the robot's radius is 0.3 m).
#include <algorithm>
#include <string>
#include <vector>

#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/planning/mpc_planner.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

constexpr int kSteps = 200;

struct CornerRun {
  std::vector<StepResult> results;
  DynoJeppConfig config;
  double resolution = 0.0;
  double worst_clearance = 1e9;  // over the executed plans, recomputed
  sim::EpisodeStatus status = sim::EpisodeStatus::kRunning;
};

template <typename Configure>
CornerRun RunCorner(const Configure& configure) {
  OccupancyGrid unused;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &unused);
  // An L-shaped corridor 1 m wide: east along y in [2, 3] from x = 1, then
  // north along x in [5, 6]; the inner corner at (5, 3).
  OccupancyGrid map = MakeEmptyGrid(8.0, 9.0);
  FillRectangle(&map, 0.0, 0.0, 8.0, 9.0);
  FillRectangle(&map, 1.0, 2.0, 6.0, 3.0, CellState::kFree);
  FillRectangle(&map, 5.0, 2.0, 6.0, 8.0, CellState::kFree);
  scenario.config.landmarks.spacing = 1.0;
  scenario.config.landmarks.heights = {0.5, 1.3};
  scenario.config.objects.clear();
  scenario.config.ego_start = {1.6, 2.5, 0.0};
  scenario.config.ego_goal = {5.5, 7.0, M_PI / 2};
  scenario.config.max_steps = kSteps;
  const Esdf esdf(map);
  CornerRun run;
  run.resolution = map.resolution;
  run.config = SimDynoJeppConfig(scenario.config, map.resolution);
  run.config.estimator.window_size = 10;
  run.config.mpc.static_obstacle_weight = 0.0;  // blind to the map
  configure(&run.config);
  sim::Simulator simulator(scenario.config, map);
  DynoJeppController controller(run.config, scenario.config, &esdf);
  while (simulator.status() == sim::EpisodeStatus::kRunning)
    simulator.Step(controller.Compute(simulator.frame()));
  run.results = controller.results();
  run.status = simulator.status();
  for (const StepResult& r : run.results) {
    if (!r.ok) continue;
    run.worst_clearance =
        std::min(run.worst_clearance,
                 MinClearanceAlong(
                     esdf, r.ego_planar, r.plan_poses, map.resolution / 4));
  }
  return run;
}

TEST(StaticCheckTest, ExecutedPlansKeepTheFootprintClearance) {
  const CornerRun run = RunCorner([](DynoJeppConfig*) {});
  const double threshold =
      FootprintClearance(run.config.robot_radius, run.resolution) +
      run.config.static_collision_margin;
  int retried = 0, braked = 0;
  for (const StepResult& r : run.results) {
    if (r.dynamic_retry) ++retried;
    if (!r.ok) {
      ++braked;
      EXPECT_NE(r.reason.find("plan collides"), std::string::npos) << r.reason;
    }
  }
  // Sampled 2x finer than the system's own check: allow the ESDF's
  // variation over a quarter cell.
  EXPECT_GE(run.worst_clearance, threshold - 0.01);
  EXPECT_GT(retried, 0);
  EXPECT_LT(braked, 5);
  EXPECT_EQ(run.status, sim::EpisodeStatus::kReachedGoal);
}

TEST(StaticCheckTest, TheCentreCheckAloneExecutesPlansIntoTheFootprint) {
  // The control: the former check (the robot's centre only, no static
  // retry) executes corner-cutting plans (so the check above is what keeps
  // them out).
  const CornerRun run = RunCorner([](DynoJeppConfig* c) {
    c->static_footprint_check = false;
    c->static_retry_weight = 0.0;
  });
  EXPECT_LT(run.worst_clearance,
            FootprintClearance(run.config.robot_radius, run.resolution) - 0.02);
}

}  // namespace
}  // namespace dynojepp
