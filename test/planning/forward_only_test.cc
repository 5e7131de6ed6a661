// The MPC drives forward only (MpcConfig::velocity_min[0] = 0): a goal
// behind or beside the robot is reached by turning (in place where needed)
// and driving forward, never by reversing blind (the camera looks forward).
// With the former reverse allowance (-0.3 m/s) the robot reversed towards
// such goals (exp01_static_boxes: all 500 steps at -0.3 m/s); the second
// test shows that the allowance still works when a caller sets it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/planning/mpc_planner.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

struct DriveStats {
  bool reached = false;
  int steps = 0;
  double min_speed = 1e9;            // executed v (m/s)
  double max_speed = -1e9;           // executed v (m/s)
  double moved_while_turning = 0.0;  // m from the start until aligned
  double final_heading_error = 0.0;  // rad, to the path's last direction
};

// Closed loop along a straight reference path from start to goal: replan
// every step with the true state, execute the command on the unicycle.
DriveStats DriveTo(const MpcConfig& config,
                   const Eigen::Vector3d& start,
                   const Eigen::Vector2d& goal,
                   int max_steps) {
  const OccupancyGrid grid = MakeEmptyGrid(12.0, 12.0);
  const Esdf esdf(grid);
  const std::vector<Eigen::Vector2d> path =
      ResamplePath({start.head<2>(), goal}, 0.1);
  const double path_heading =
      std::atan2(goal.y() - start.y(), goal.x() - start.x());
  MpcPlanner planner(config, &esdf);
  Eigen::Vector3d x = start;
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  double progress = 0.0;
  bool aligned = false;
  DriveStats run;
  for (int k = 0; k < max_steps; ++k) {
    const LocalGoal carrot = SelectLocalGoal(path, x.head<2>(), 2.4, &progress);
    const MpcResult r = planner.Plan(x, v, a, carrot.pose, carrot.is_final);
    EXPECT_TRUE(r.ok()) << "step " << k << ": " << r.reason;
    v = r.velocity;
    a = r.acceleration;
    run.min_speed = std::min(run.min_speed, v[0]);
    run.max_speed = std::max(run.max_speed, v[0]);
    x = UnicyclePropagate(x, v, config.dt);
    if (!aligned && std::abs(WrapAngle(x[2] - path_heading)) < M_PI / 4) {
      aligned = true;
      run.moved_while_turning = (x.head<2>() - start.head<2>()).norm();
    }
    run.steps = k + 1;
    if ((x.head<2>() - goal).norm() < 0.1 && v.norm() < 0.1) {
      run.reached = true;
      break;
    }
  }
  run.final_heading_error = std::abs(WrapAngle(x[2] - path_heading));
  std::printf(
      "[ run ] reached %d in %d steps, v in [%.3f, %.3f] m/s, moved %.2f m "
      "while turning, final heading error %.2f rad\n",
      run.reached,
      run.steps,
      run.min_speed,
      run.max_speed,
      run.moved_while_turning,
      run.final_heading_error);
  return run;
}

TEST(MpcForwardOnlyTest, GoalBehindIsReachedByTurningNotReversing) {
  MpcConfig config;  // defaults: forward only
  EXPECT_EQ(config.velocity_min[0], 0.0);
  // Goal 4 m straight behind, then 3 m to the side (exp01's start: the
  // global path leaves at 90 degrees to the robot's heading).
  for (const auto& [start, goal] : {std::pair<Eigen::Vector3d, Eigen::Vector2d>{
                                        {8.0, 6.0, 0.0}, {4.0, 6.0}},
                                    std::pair<Eigen::Vector3d, Eigen::Vector2d>{
                                        {3.0, 2.0, 0.0}, {3.0, 5.0}}}) {
    SCOPED_TRACE(goal.transpose());
    const DriveStats run = DriveTo(config, start, goal, 250);
    EXPECT_TRUE(run.reached) << "steps " << run.steps;
    // Never backwards (the command is clamped to the limits exactly).
    EXPECT_GE(run.min_speed, 0.0);
    EXPECT_GT(run.max_speed, 0.8);
    if (goal.y() == start.y()) {
      // Straight behind: it turned (nearly) in place, then drove forward
      // facing the goal. (Beside: it swings an arc through free space.)
      EXPECT_LT(run.moved_while_turning, 0.5);
      EXPECT_LT(run.final_heading_error, 0.3);
    }
  }
}

TEST(MpcForwardOnlyTest, AReverseAllowanceIsHonouredWhenSet) {
  MpcConfig config;
  config.velocity_min[0] = -0.3;
  // A goal 1 m straight behind: with the allowance the robot backs up
  // (within the limit) rather than turning around.
  const DriveStats run = DriveTo(config, {8.0, 6.0, 0.0}, {7.0, 6.0}, 250);
  EXPECT_LT(run.min_speed, -0.1);
  EXPECT_GE(run.min_speed, -0.3 - 1e-12);
}

}  // namespace
}  // namespace dynojepp
