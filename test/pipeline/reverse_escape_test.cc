// The joint step's reverse escape (DynoJeppConfig::reverse_escape_speed):
// a forward-only robot that stops in front of an object that does not yield
// is driven into; when the plan fails the checks after the retry and the
// braking roll-out would also meet the predicted object, the planning stage
// is re-solved with a bounded reverse speed and executed if it passes the
// object and static footprint checks. Closed loop in the simulator (exp03's
// sensors): a dead-end corridor 1 m wide (robot and object radius 0.3 m:
// no room to pass), the goal beyond an object that drives head-on down the
// corridor (behaviour path, never yields) at 0.25 m/s and stops 2.1 m from
// the dead end.
#include <algorithm>
#include <cmath>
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

constexpr int kSteps = 170;

struct AisleRun {
  std::vector<StepResult> results;
  DynoJeppConfig config;
  double resolution = 0.0;
  sim::EpisodeSummary summary;
  double min_object_gap = 1e9;        // surface gap, ground truth, every step
  double min_static_clearance = 1e9;  // ESDF at the true ego pose
  double min_velocity = 0.0;          // executed commands
  int escapes = 0;
};

AisleRun RunAisle(double reverse_escape_speed) {
  OccupancyGrid unused;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &unused);
  // A corridor along y in [2, 3], closed at x = 0.5 (the dead end behind the
  // ego) and at x = 9.5.
  OccupancyGrid map = MakeEmptyGrid(10.0, 5.0);
  FillRectangle(&map, 0.0, 0.0, 10.0, 5.0);
  FillRectangle(&map, 0.5, 2.0, 9.5, 3.0, CellState::kFree);
  scenario.config.landmarks.spacing = 1.0;
  scenario.config.landmarks.heights = {0.5, 1.3};
  scenario.config.ego_start = {2.6, 2.5, 0.0};
  scenario.config.ego_goal = {9.0, 2.5, 0.0};
  scenario.config.max_steps = kSteps;
  sim::ObjectSpec& o = scenario.config.objects.at(0);
  o.behaviour = sim::ObjectBehaviour::kPath;
  o.radius = 0.3;
  o.speed = 0.25;
  o.start_delay = 0.0;
  o.waypoints = {{5.0, 2.5, 0.0}, {2.6, 2.5, 0.0}};
  scenario.config.objects.resize(1);
  const Esdf esdf(map);
  AisleRun run;
  run.resolution = map.resolution;
  run.config = SimDynoJeppConfig(scenario.config, map.resolution);
  run.config.estimator.window_size = 10;
  run.config.reverse_escape_speed = reverse_escape_speed;
  run.config.check_executed_rollout = true;
  sim::Simulator simulator(scenario.config, map);
  DynoJeppController controller(run.config, scenario.config, &esdf);
  controller.set_keep_all_results(true);
  while (simulator.status() == sim::EpisodeStatus::kRunning) {
    simulator.Step(controller.Compute(simulator.frame()));
    const sim::PlanarPose& ego = simulator.ego_pose();
    for (const sim::ObjectAgent& a : simulator.objects()) {
      const sim::PlanarPose& p = a.state().pose;
      run.min_object_gap =
          std::min(run.min_object_gap,
                   std::hypot(ego.x - p.x, ego.y - p.y) -
                       scenario.config.ego.radius - a.spec().radius);
    }
    run.min_static_clearance = std::min(run.min_static_clearance,
                                        esdf.Evaluate(ego.x, ego.y, nullptr));
  }
  run.results = controller.results();
  run.summary = simulator.summary();
  for (const StepResult& r : run.results) {
    run.min_velocity = std::min(run.min_velocity, r.velocity[0]);
    if (r.reverse_escape) ++run.escapes;
  }
  return run;
}

TEST(ReverseEscapeTest, BacksAwayFromAnObjectThatDoesNotYield) {
  const AisleRun run = RunAisle(0.3);
  EXPECT_GT(run.escapes, 0);
  EXPECT_LT(run.min_velocity, -0.05);
  EXPECT_GE(run.min_velocity, -0.3 - 1e-9);  // bounded by the allowance
  EXPECT_GT(run.min_object_gap, 0.0);
  EXPECT_NE(run.summary.status, sim::EpisodeStatus::kObjectCollision);
  EXPECT_NE(run.summary.status, sim::EpisodeStatus::kStaticCollision);
  // The escape plans keep the footprint off the dead end's wall.
  EXPECT_GT(run.min_static_clearance,
            FootprintClearance(run.config.robot_radius, run.resolution) - 0.02);
  for (const StepResult& r : run.results) {
    if (!r.reverse_escape) continue;
    EXPECT_TRUE(r.ok) << r.reason;
    EXPECT_GE(r.object_gap.gap, run.config.dynamic_collision_margin);
  }
}

TEST(ReverseEscapeTest, TheForwardOnlyRobotIsDrivenInto) {
  // The control: without the escape the robot brakes in place and the
  // object drives into it (so the escape is what keeps the gap positive).
  const AisleRun run = RunAisle(0.0);
  EXPECT_EQ(run.escapes, 0);
  EXPECT_GE(run.min_velocity, 0.0);
  EXPECT_EQ(run.summary.status, sim::EpisodeStatus::kObjectCollision);
}

}  // namespace
}  // namespace dynojepp
