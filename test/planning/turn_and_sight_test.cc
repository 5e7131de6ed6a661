// Three planning helpers of the session-4 closed-loop fixes (issue #6):
//  * AimLocalGoal: a stopped forward-only robot facing away from a close
//    goal turns toward it (without it, the planned positions do not depend
//    on the headings at v = 0 and the robot turned at ~0.1 rad/s and timed
//    out in the randomised sweep);
//  * FootprintClearance: an ESDF value at or above it keeps the robot's
//    disc off every occupied cell (checked against the simulator's exact
//    disc-cell test), and the radius alone does not;
//  * VisibleLocalGoal: a carrot behind a wall is pulled back along the path
//    to a point in sight.
#include <cmath>
#include <random>
#include <vector>

#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/planning/mpc_planner.h"
#include "dynojepp/sim/collision.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(AimLocalGoalTest, OnlyAGoalBehindIsAimedAt) {
  const MpcConfig config;
  MpcTask task;
  // Ahead-left (45 deg off): unchanged.
  task.local_goal = Eigen::Vector3d(2.0, 1.0, 0.3);
  EXPECT_FALSE(AimLocalGoal(config, Eigen::Vector3d(1.0, 0.0, 0.0), &task));
  EXPECT_EQ(task.local_goal, Eigen::Vector3d(2.0, 1.0, 0.3));
  EXPECT_LT(task.goal_heading_sqrt_info, 0.0);
  // Behind-left (135 deg off): the heading becomes the bearing, 3 pi / 4.
  task.local_goal = Eigen::Vector3d(0.0, 1.0, 0.3);
  EXPECT_TRUE(AimLocalGoal(config, Eigen::Vector3d(1.0, 0.0, 0.0), &task));
  EXPECT_NEAR(task.local_goal[2], 0.75 * M_PI, 1e-12);
  EXPECT_EQ(task.local_goal.head<2>(), Eigen::Vector2d(0.0, 1.0));
  EXPECT_EQ(task.goal_heading_sqrt_info, config.turn_heading_sqrt_info);
  // Closer than turn_toward_goal_min_distance: unchanged.
  task = MpcTask();
  task.local_goal = Eigen::Vector3d(0.8, 0.0, 0.3);
  EXPECT_FALSE(AimLocalGoal(config, Eigen::Vector3d(1.0, 0.0, 0.0), &task));
  // Off, and a goal at the robot.
  MpcConfig off;
  off.turn_toward_goal_angle = 0.0;
  task = MpcTask();
  task.local_goal = Eigen::Vector3d(0.0, 1.0, 0.3);
  EXPECT_FALSE(AimLocalGoal(off, Eigen::Vector3d(1.0, 0.0, 0.0), &task));
  task.local_goal = Eigen::Vector3d(1.0, 0.0, 0.3);
  EXPECT_FALSE(AimLocalGoal(config, Eigen::Vector3d(1.0, 0.0, M_PI), &task));
}

// Closed loop from rest facing east, the final goal 0.6 m straight behind
// with the robot's own heading (the heading term then pulls nowhere): the
// sweep's stuck case (seed 10: 0.59 m behind, stopped, 95 steps).
int StepsToCloseGoalBehind(const MpcConfig& config, int max_steps) {
  const OccupancyGrid grid = MakeEmptyGrid(12.0, 12.0);
  const Esdf esdf(grid);
  MpcPlanner planner(config, &esdf);
  Eigen::Vector3d x(8.0, 6.0, 0.0);
  const Eigen::Vector3d goal(7.4, 6.0, 0.0);
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  for (int k = 0; k < max_steps; ++k) {
    const MpcResult r = planner.Plan(x, v, a, goal, /*stop_at_goal=*/true);
    EXPECT_TRUE(r.ok()) << r.reason;
    v = r.velocity;
    a = r.acceleration;
    EXPECT_GE(v[0], 0.0);  // forward only
    x = UnicyclePropagate(x, v, config.dt);
    if ((x.head<2>() - goal.head<2>()).norm() < 0.2) return k + 1;
  }
  return -1;
}

TEST(AimLocalGoalTest, AStoppedRobotTurnsTowardACloseGoalBehind) {
  const MpcConfig config;  // forward only, aiming on
  const int steps = StepsToCloseGoalBehind(config, 100);
  EXPECT_GT(steps, 0) << "not within 0.2 m of the goal in 10 s";
}

TEST(AimLocalGoalTest, WithoutAimingTheStoppedRobotStaysStuck) {
  // The control: the same start with the aiming off does not arrive
  // (so the aiming is what turns the robot).
  MpcConfig config;
  config.turn_toward_goal_angle = 0.0;
  EXPECT_EQ(StepsToCloseGoalBehind(config, 100), -1);
}

TEST(FootprintClearanceTest, KeepsTheDiscOffEveryOccupiedCell) {
  OccupancyGrid grid = MakeEmptyGrid(6.0, 6.0);
  FillRectangle(&grid, 2.0, 2.0, 3.0, 2.6);   // a box with corners
  FillRectangle(&grid, 3.7, 1.0, 3.75, 4.0);  // a one-cell wall
  const Esdf esdf(grid);
  const double radius = 0.3;
  const double threshold = FootprintClearance(radius, grid.resolution);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.8, 5.2);
  int checked = 0, radius_only_hits = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = u(rng), y = u(rng);
    const double d = esdf.Sample(x, y);
    const bool hits = sim::DiscHitsOccupied(grid, x, y, radius);
    if (d >= threshold) {
      ++checked;
      EXPECT_FALSE(hits) << x << " " << y << " esdf " << d;
    } else if (d >= radius && hits) {
      ++radius_only_hits;  // the radius alone would have accepted it
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(radius_only_hits, 0);
}

TEST(VisibleLocalGoalTest, ACarrotBehindAWallIsPulledBackIntoSight) {
  // A wall from (4, 0) to (4.2, 5); the path runs north at x = 3 to y = 6,
  // round the wall's end and back south at x = 5.
  OccupancyGrid grid = MakeEmptyGrid(10.0, 10.0);
  FillRectangle(&grid, 4.0, 0.0, 4.2, 5.0);
  const Esdf esdf(grid);
  const std::vector<Eigen::Vector2d> path =
      ResamplePath({{3.0, 1.0}, {3.0, 6.0}, {5.0, 6.0}, {5.0, 1.0}}, 0.1);
  // The robot left the path: at (3.5, 4.0), past the corner's projection.
  const Eigen::Vector2d robot(3.5, 4.0);
  double progress = 0.0;
  LocalGoal carrot = SelectLocalGoal(path, robot, 6.0, &progress);
  // The carrot is on the far side of the wall (x = 5, below its end).
  ASSERT_GT(carrot.pose.x(), 4.5);
  ASSERT_LT(carrot.pose.y(), 5.0);
  const LocalGoal seen = VisibleLocalGoal(path, robot, carrot, esdf, 0.3);
  EXPECT_LT(seen.arc_length, carrot.arc_length);
  EXPECT_GE(seen.arc_length, carrot.progress);
  EXPECT_FALSE(seen.is_final);
  // In sight: the straight segment keeps 0.3 m (sampled independently).
  for (int i = 0; i <= 1000; ++i) {
    const Eigen::Vector2d p =
        robot + (seen.pose.head<2>() - robot) * i / 1000.0;
    EXPECT_GE(esdf.Sample(p.x(), p.y()), 0.3 - 1e-9) << p.transpose();
  }
  // The farthest in sight: 0.1 m further along is not.
  const Eigen::Vector3d next = PathPoseAt(path, seen.arc_length + 0.1);
  double worst = 1e9;
  for (int i = 0; i <= 1000; ++i) {
    const Eigen::Vector2d p = robot + (next.head<2>() - robot) * i / 1000.0;
    worst = std::min(worst, esdf.Sample(p.x(), p.y()));
  }
  EXPECT_LT(worst, 0.3);
  // A carrot already in sight is kept.
  const Eigen::Vector2d on_path(3.0, 1.5);
  double p2 = 0.0;
  const LocalGoal near = SelectLocalGoal(path, on_path, 2.0, &p2);
  const LocalGoal kept = VisibleLocalGoal(path, on_path, near, esdf, 0.3);
  EXPECT_EQ(kept.arc_length, near.arc_length);
  EXPECT_EQ(kept.pose, near.pose);
}

}  // namespace
}  // namespace dynojepp
