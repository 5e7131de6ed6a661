#include "dynojepp/sim/route_controller.h"

#include <set>
#include <string>

#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/scenario.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

struct BlindRun {
  EpisodeSummary summary;
  std::set<int> objects_seen;  // before the end of the episode
};

// `route` replaces the scenario's route (start, ego_route, goal) if given.
BlindRun RunBlind(const std::string& name,
                  const std::vector<Waypoint>& route = {}) {
  OccupancyGrid map;
  const Scenario s =
      LoadScenario(testing::ScenarioDir() + "/" + name + ".yaml", &map);
  Simulator sim(s.config, map);
  RouteController controller(
      &sim, route.empty() ? ScenarioRoute(s) : route, 0.7);
  BlindRun run;
  while (sim.status() == EpisodeStatus::kRunning) {
    for (const ObjectPointMeasurement& m : sim.frame().object_points) {
      run.objects_seen.insert(m.object_id);
    }
    sim.Step(controller.Compute(sim.frame()));
  }
  run.summary = sim.summary();
  // The objects themselves never enter a wall or shelf.
  for (const GroundTruthFrame& gt : sim.ground_truth()) {
    for (size_t j = 0; j < gt.objects.size(); ++j) {
      EXPECT_FALSE(DiscHitsOccupied(map,
                                    gt.objects[j].pose.x,
                                    gt.objects[j].pose.y,
                                    s.config.objects[j].radius))
          << name << " object " << gt.objects[j].object_id << " at frame "
          << gt.k;
    }
  }
  return run;
}

// The scenarios are real tests of avoidance: a robot that drives its
// reference route at 0.7 m/s without looking reaches the goal in the static
// experiments and is hit in the dynamic ones, by an object it could have
// seen coming. The reactive object of exp03_reactive (a large cart in a
// 2.2 m aisle) cannot clear the centre line alone, so a blind robot on it is
// hit too; but it does move aside for one that keeps to its own side.
TEST(RouteControllerTest, BlindRunsShowTheScenariosAreRealEncounters) {
  for (const char* name : {"exp01_static_boxes", "exp02_static_aisle"}) {
    SCOPED_TRACE(name);
    const BlindRun run = RunBlind(name);
    EXPECT_EQ(run.summary.status, EpisodeStatus::kReachedGoal);
    // The reference lines pass close to the boxes (paper Sec. VII-B).
    EXPECT_LT(run.summary.min_static_clearance, 0.25);
    EXPECT_GT(run.summary.min_static_clearance, 0.0);
  }
  for (const char* name : {"exp03_head_on",
                           "exp04_crossing",
                           "exp05_overtaking",
                           "exp06_stopping",
                           "exp07_turn_into_aisle",
                           "exp08_two_objects",
                           "exp09_three_objects",
                           "exp10_wait_crossing",
                           "exp03_reactive"}) {
    SCOPED_TRACE(name);
    const BlindRun run = RunBlind(name);
    EXPECT_EQ(run.summary.status, EpisodeStatus::kObjectCollision);
    EXPECT_EQ(run.objects_seen.count(run.summary.colliding_object_id), 1u);
  }
  // Keeping to the south side of A1 (0.45 m from its wall, y = 6.0): the
  // object yields the rest and both pass.
  const std::vector<Waypoint> south = {
      {8.0, 7.1, 0.0}, {9.5, 6.45, 0.0}, {20.0, 6.45, 0.0}, {21.0, 7.1, 0.0}};
  const BlindRun reactive = RunBlind("exp03_reactive", south);
  EXPECT_EQ(reactive.summary.status, EpisodeStatus::kReachedGoal);
  EXPECT_GT(reactive.summary.min_object_clearance, 0.0);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp
