// The joint step's plan check against the predicted objects
// (DynoJeppConfig::dynamic_collision_check): a plan that drives into a
// predicted object is never executed. It is solved once more with stiffer
// dynamic obstacle factors and, if it still meets the object, the step
// brakes. To get a plan through an object, the planner is made blind to
// objects (dynamic_obstacle_weight = 0); the check does not depend on the
// planner's weights. Closed loop in the simulator: exp03's aisle with its
// object standing 1.8 m in front of the ego.
#include <algorithm>
#include <string>
#include <vector>

#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

constexpr int kSteps = 15;

struct StandingRun {
  std::vector<StepResult> results;
  std::vector<Eigen::Vector2d> velocities;  // v_k given to each step
  DynoJeppConfig config;
  sim::EpisodeStatus status = sim::EpisodeStatus::kRunning;
};

// The surface gap between a step's plan and its predictions, computed from
// the result alone (independent of the system's own check).
double PlanGap(const StepResult& r, double robot_radius, double radius) {
  std::vector<PredictedDisc> discs;
  for (const ObjectPrediction& p : r.predictions) {
    PredictedDisc d;
    d.radius = radius;
    for (size_t i = 0; i < p.frames.size(); ++i) {
      if (p.frames[i] == r.frame + 1 + static_cast<int64_t>(d.centres.size()))
        d.centres.push_back(p.poses[i].translation().head<2>());
    }
    discs.push_back(d);
  }
  return MinObjectGap(r.plan_poses, discs, robot_radius).gap;
}

template <typename Configure>
StandingRun RunStandingObject(const Configure& configure) {
  OccupancyGrid map;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &map);
  scenario.config.landmarks.spacing = 1.0;
  scenario.config.landmarks.heights = {0.5, 1.3};
  // The object stands on the aisle's centre line in front of the ego
  // (start 3.0 13.6, heading east), facing it.
  EXPECT_EQ(scenario.config.objects.size(), 1u);
  sim::ObjectSpec& o = scenario.config.objects.at(0);
  o.waypoints = {{4.8, 13.6, 0.0}, {3.0, 13.6, 0.0}};
  o.start_delay = 1000.0;
  const Esdf esdf(map);
  StandingRun run;
  run.config = SimDynoJeppConfig(scenario.config, map.resolution);
  run.config.estimator.window_size = 10;
  run.config.mpc.dynamic_obstacle_weight = 0.0;  // blind to the object
  configure(&run.config);
  sim::Simulator simulator(scenario.config, map);
  DynoJeppController controller(run.config, scenario.config, &esdf);
  for (int k = 0;
       k < kSteps && simulator.status() == sim::EpisodeStatus::kRunning;
       ++k) {
    const sim::Frame& frame = simulator.frame();
    run.velocities.emplace_back(frame.executed_velocity.v,
                                frame.executed_velocity.omega);
    simulator.Step(controller.Compute(frame));
  }
  run.results = controller.results();
  run.status = simulator.status();
  return run;
}

TEST(PlanCheckTest, APlanThroughAPredictedObjectIsRejectedAndTheRobotBrakes) {
  const StandingRun run = RunStandingObject([](DynoJeppConfig* c) {
    c->dynamic_retry_weight = 0.0;  // no retry: the check alone
  });
  int rejected = 0;
  for (size_t k = 0; k < run.results.size(); ++k) {
    const StepResult& r = run.results[k];
    if (r.ok) {
      // Every executed plan keeps the margin to every prediction.
      if (!r.predictions.empty()) {
        EXPECT_GE(PlanGap(r, run.config.robot_radius, 0.3),
                  run.config.dynamic_collision_margin - 1e-9)
            << "step " << k;
      }
      continue;
    }
    ++rejected;
    EXPECT_THAT(r.reason, HasSubstr("plan meets predicted object 1"));
    EXPECT_LT(r.object_gap.gap, run.config.dynamic_collision_margin);
    EXPECT_EQ(r.acceleration,
              BrakingAcceleration(run.config.mpc, run.velocities[k]))
        << "step " << k;
  }
  EXPECT_GT(rejected, 0);
  EXPECT_NE(run.status, sim::EpisodeStatus::kObjectCollision);
}

TEST(PlanCheckTest, WithoutTheCheckThePlanDrivesThroughTheObject) {
  // The control: the same run without the check executes plans through the
  // predicted object (so the check above is what stops them).
  const StandingRun run = RunStandingObject(
      [](DynoJeppConfig* c) { c->dynamic_collision_check = false; });
  double worst = 1e9;
  for (const StepResult& r : run.results) {
    EXPECT_TRUE(r.ok) << r.reason;
    if (r.ok && !r.predictions.empty())
      worst = std::min(worst, PlanGap(r, run.config.robot_radius, 0.3));
  }
  EXPECT_LT(worst, 0.0);
}

TEST(PlanCheckTest, TheRetryWithStifferFactorsFindsASafePlan) {
  // Blind planner, but the retry adds dynamic obstacle factors of weight
  // 300: the re-solved plan stops short of the object or passes it.
  // The gap beside the object is 0.9 m and the robot needs 0.825 m with the
  // dynamic safety and the static footprint margin (DynoJeppConfig): the
  // retried plan may end a few mm inside the static margin, and that step
  // brakes (measured: 1 of 15 steps, ESDF 0.3542 m < 0.3554 m). Never for
  // the object.
  const StandingRun run = RunStandingObject([](DynoJeppConfig*) {});
  int retried = 0, braked = 0;
  for (size_t k = 0; k < run.results.size(); ++k) {
    const StepResult& r = run.results[k];
    if (!r.ok) {
      ++braked;
      EXPECT_THAT(r.reason, HasSubstr("plan collides")) << "step " << k;
    }
    if (r.dynamic_retry) ++retried;
    if (r.ok && !r.predictions.empty()) {
      EXPECT_GE(PlanGap(r, run.config.robot_radius, 0.3),
                run.config.dynamic_collision_margin - 1e-9)
          << "step " << k;
    }
  }
  EXPECT_GT(retried, 0);
  EXPECT_LE(braked, 2);
  EXPECT_NE(run.status, sim::EpisodeStatus::kObjectCollision);
}

}  // namespace
}  // namespace dynojepp
