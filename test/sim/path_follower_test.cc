#include "dynojepp/sim/path_follower.h"

#include <cmath>

#include "dynojepp/sim/collision.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/object_agent.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

struct Trace {
  std::vector<double> t;
  std::vector<ObjectState> states;
};

Trace Simulate(const ObjectSpec& spec,
               const OccupancyGrid& grid,
               int steps,
               double dt = 0.1) {
  ObjectAgent agent(spec);
  Trace run;
  EgoView far_away;
  far_away.position = Eigen::Vector2d(-100, -100);
  for (int k = 0; k < steps; ++k) {
    run.t.push_back(k * dt);
    run.states.push_back(agent.state());
    agent.Apply(agent.ComputeCommand(k * dt, dt, far_away, grid), dt);
  }
  return run;
}

double MinDistance(const Trace& run, double x, double y) {
  double best = 1e9;
  for (const ObjectState& s : run.states) {
    best = std::min(best, std::hypot(s.pose.x - x, s.pose.y - y));
  }
  return best;
}

TEST(PathFollowerTest, ReachesWaypointsWaitsAndStops) {
  const OccupancyGrid grid =
      LoadOccupancyGrid(testing::WarehouseYaml());
  ObjectSpec spec;
  spec.speed = 0.8;
  spec.max_accel = 1.0;
  spec.start_delay = 1.0;
  // Along A1, up the cross aisle (a 90 degree turn), a 3 s stop, into A2.
  spec.waypoints = {
      {3.0, 7.1, 0.0}, {12.0, 7.1, 0.0}, {12.0, 10.3, 3.0}, {18.0, 10.45, 0.0}};
  const Trace run = Simulate(spec, grid, 600);
  // Start delay: standing still at the first waypoint.
  for (size_t k = 0; k < run.t.size() && run.t[k] <= 1.0; ++k) {
    EXPECT_DOUBLE_EQ(run.states[k].pose.x, 3.0);
    EXPECT_DOUBLE_EQ(run.states[k].twist.v, 0.0);
  }
  EXPECT_LT(MinDistance(run, 12.0, 7.1), PathFollower::kPassTolerance);
  EXPECT_LT(MinDistance(run, 12.0, 10.3), PathFollower::kStopTolerance + 1e-3);
  const ObjectState& end = run.states.back();
  EXPECT_LT(std::hypot(end.pose.x - 18.0, end.pose.y - 10.45), 0.06);
  EXPECT_NEAR(end.twist.v, 0.0, 1e-12);
  // Speed and acceleration limits; the stop lasts at least its wait.
  int standing_steps = 0;
  int longest_stand = 0;
  for (size_t k = 1; k < run.states.size(); ++k) {
    EXPECT_LE(run.states[k].twist.v, spec.speed + 1e-12);
    EXPECT_GE(run.states[k].twist.v, 0.0);
    EXPECT_LE(std::abs(run.states[k].twist.v - run.states[k - 1].twist.v),
              spec.max_accel * 0.1 + 1e-12);
    EXPECT_LE(std::abs(run.states[k].twist.omega), spec.max_yaw_rate + 1e-12);
    const bool near_stop = std::hypot(run.states[k].pose.x - 12.0,
                                      run.states[k].pose.y - 10.3) < 0.1;
    if (near_stop && run.states[k].twist.v < 1e-9 && run.t[k] > 2.0) {
      ++standing_steps;
    } else {
      longest_stand = std::max(longest_stand, standing_steps);
      standing_steps = 0;
    }
  }
  EXPECT_GE(longest_stand, 29);
  // It never scrapes a wall with its 0.3 m body.
  for (const ObjectState& s : run.states) {
    EXPECT_FALSE(DiscHitsOccupied(grid, s.pose.x, s.pose.y, spec.radius))
        << s.pose.x << " " << s.pose.y;
  }
}

TEST(PathFollowerTest, CruisesAtItsSpeedAndTracksTheLine) {
  const OccupancyGrid grid = testing::EmptyGrid(400, 100, 0.05);
  ObjectSpec spec;
  spec.speed = 0.6;
  spec.waypoints = {{1.0, 2.5, 0.0}, {19.0, 2.5, 0.0}};
  const Trace run = Simulate(spec, grid, 400);
  // Mid-run: at cruise speed, on the line.
  const ObjectState& mid = run.states[150];
  EXPECT_NEAR(mid.twist.v, 0.6, 1e-12);
  EXPECT_NEAR(mid.pose.y, 2.5, 1e-9);
  // Time to goal ~ length / speed + accel/decel overhead (0.6 / 1.0 s).
  int arrival = -1;
  for (size_t k = 0; k < run.states.size(); ++k) {
    if (std::abs(run.states[k].pose.x - 19.0) < 0.06 &&
        run.states[k].twist.v < 1e-9) {
      arrival = static_cast<int>(k);
      break;
    }
  }
  ASSERT_GT(arrival, 0);
  EXPECT_NEAR(arrival * 0.1, 18.0 / 0.6 + 0.6, 0.6);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp
