#include "dynojepp/planning/mpc_planner.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <random>

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/planning/global_planner.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

// Tolerances stated by these tests. The limit factors are soft hinges with
// weight 100, so plans may exceed a bound slightly.
constexpr double kLimitTolerance = 0.02;      // in the limits' units
constexpr double kClearanceTolerance = 0.03;  // m, below d_os

OccupancyGrid EmptyGrid(double width_m, double height_m) {
  return MakeEmptyGrid(width_m, height_m);
}

void FillBox(OccupancyGrid* g, double x0, double y0, double x1, double y1) {
  FillRectangle(g, x0, y0, x1, y1);
}

// The exact unicycle: constant (v, w) over dt, integrated along the arc.
Eigen::Vector3d ExactUnicycle(const Eigen::Vector3d& x,
                              const Eigen::Vector2d& v,
                              double dt) {
  const double th = x[2];
  const double w = v[1];
  if (std::abs(w) < 1e-9) {
    return Eigen::Vector3d(
        x[0] + v[0] * dt * std::cos(th), x[1] + v[0] * dt * std::sin(th), th);
  }
  return Eigen::Vector3d(
      x[0] + v[0] / w * (std::sin(th + w * dt) - std::sin(th)),
      x[1] - v[0] / w * (std::cos(th + w * dt) - std::cos(th)),
      th + w * dt);
}

void ExpectPlanWithinLimits(const MpcConfig& c, const MpcResult& r) {
  for (int i = 0; i < c.horizon; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_LE(r.velocities[i][j], c.velocity_max[j] + kLimitTolerance);
      EXPECT_GE(r.velocities[i][j], c.velocity_min[j] - kLimitTolerance);
      EXPECT_LE(r.accelerations[i][j], c.acceleration_max[j] + kLimitTolerance);
      EXPECT_GE(r.accelerations[i][j], c.acceleration_min[j] - kLimitTolerance);
    }
  }
}

struct RunStats {
  bool reached = false;
  bool collided = false;
  int steps = 0;
  int failures = 0;
  double min_clearance = 1e9;  // of the executed trajectory (exact ESDF)
  double max_plan_violation = 0.0;
};

// Closed loop: replan every step with the true state, execute the command on
// the exact unicycle; the carrot comes from the global path.
RunStats RunClosedLoop(const MpcConfig& config,
                       const Esdf& esdf,
                       const OccupancyGrid& grid,
                       const Eigen::Vector3d& start,
                       const Eigen::Vector2d& goal,
                       double robot_radius,
                       int max_steps,
                       bool hug_obstacles = false) {
  GlobalPlannerOptions gopt;
  gopt.robot_radius = robot_radius + 0.1;
  gopt.inflation_radius = 1.2;
  if (hug_obstacles) {
    // The shortest path that keeps only 0.3 m, less than d_os: as in the
    // paper's experiments, the reference passes close to obstacles and the
    // local planner has to keep its clearance by itself.
    gopt.robot_radius = 0.3;
    gopt.inflation_radius = 0.3;
  }
  const GlobalPlanner global(&esdf, gopt);
  const GlobalPlanResult path = global.Plan(start.head<2>(), goal);
  EXPECT_TRUE(path.ok) << path.message;
  RunStats stats;
  if (!path.ok) return stats;
  const std::vector<Eigen::Vector2d> ref = ResamplePath(path.path, 0.1);
  MpcPlanner planner(config, &esdf);
  Eigen::Vector3d x = start;
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  Eigen::Vector2d a_prev = Eigen::Vector2d::Zero();
  double progress = 0.0;
  const double lookahead = 2.5;
  for (int k = 0; k < max_steps; ++k) {
    const LocalGoal carrot =
        SelectLocalGoal(ref, x.head<2>(), lookahead, &progress);
    const MpcResult r =
        planner.Plan(x, v, a_prev, carrot.pose, carrot.is_final);
    if (!r.ok()) ++stats.failures;
    if (r.ok()) {
      for (int i = 0; i < config.horizon; ++i) {
        for (int j = 0; j < 2; ++j) {
          stats.max_plan_violation =
              std::max({stats.max_plan_violation,
                        r.velocities[i][j] - config.velocity_max[j],
                        config.velocity_min[j] - r.velocities[i][j],
                        r.accelerations[i][j] - config.acceleration_max[j],
                        config.acceleration_min[j] - r.accelerations[i][j]});
        }
      }
    }
    const Eigen::Vector3d x_next = ExactUnicycle(x, r.velocity, config.dt);
    // Clearance of the executed motion, checked finely along the arc.
    for (int s = 1; s <= 10; ++s) {
      const Eigen::Vector3d xs =
          ExactUnicycle(x, r.velocity, config.dt * s / 10);
      const double d = esdf.Sample(xs.x(), xs.y());
      stats.min_clearance = std::min(stats.min_clearance, d);
      if (d < robot_radius || grid.IsOccupiedAt(xs.x(), xs.y())) {
        stats.collided = true;
      }
    }
    x = x_next;
    a_prev = r.acceleration;
    v = r.velocity;
    stats.steps = k + 1;
    if (stats.collided) break;
    if ((x.head<2>() - goal).norm() < 0.1 && v.norm() < 0.1) {
      stats.reached = true;
      break;
    }
  }
  std::printf(
      "[ run ] reached %d collided %d steps %d failures %d min clearance "
      "%.3f m, max limit violation in plans %.4f, path %.2f m\n",
      stats.reached,
      stats.collided,
      stats.steps,
      stats.failures,
      stats.min_clearance,
      stats.max_plan_violation,
      path.length);
  return stats;
}

TEST(MpcPlannerTest, FreeSpaceReachesTheGoalWithinLimits) {
  const OccupancyGrid grid = EmptyGrid(10.0, 10.0);
  const Esdf esdf(grid);
  const MpcConfig config;
  const RunStats stats =
      RunClosedLoop(config, esdf, grid, {1.5, 1.5, 0.0}, {7.0, 6.0}, 0.25, 300);
  EXPECT_TRUE(stats.reached) << "steps " << stats.steps;
  EXPECT_FALSE(stats.collided);
  EXPECT_EQ(stats.failures, 0);
  EXPECT_LE(stats.max_plan_violation, kLimitTolerance);
  // About 7.1 m at <= 1 m/s, plus acceleration and turning.
  EXPECT_LT(stats.steps, 160);
}

TEST(MpcPlannerTest, OnePlanRespectsLimitsAndHeadsForTheGoal) {
  const OccupancyGrid grid = EmptyGrid(12.0, 12.0);
  const Esdf esdf(grid);
  MpcConfig config;
  MpcPlanner planner(config, &esdf);
  // Goal far ahead: the plan accelerates to the speed limit.
  const MpcResult r = planner.Plan({2, 6, 0}, {0.5, 0}, {0, 0}, {10, 6, 0});
  ASSERT_TRUE(r.ok()) << r.reason;
  ExpectPlanWithinLimits(config, r);
  EXPECT_GT(r.poses.back().x(), 2.0 + 1.5);
  EXPECT_GT(r.velocities.back()[0], 0.9);
  EXPECT_NEAR(r.velocity[0], 0.5 + r.acceleration[0] * config.dt, 1e-12);
  EXPECT_GT(r.acceleration[0], 0.0);
  // Motion model holds along the plan (near-hard constraint).
  Eigen::Vector3d x(2, 6, 0);
  for (int i = 0; i < config.horizon; ++i) {
    const Eigen::Vector3d f = UnicyclePropagate(x, r.velocities[i], config.dt);
    EXPECT_LT((f - r.poses[i]).head<2>().norm(), 5e-3);
    x = r.poses[i];
  }
  // A turn in place toward a goal behind: angular limits respected.
  planner.Reset();
  const MpcResult turn = planner.Plan({6, 6, 0}, {0, 0}, {0, 0}, {4, 6, M_PI});
  ASSERT_TRUE(turn.ok()) << turn.reason;
  ExpectPlanWithinLimits(config, turn);
}

TEST(MpcPlannerTest, CorridorWithABoxKeepsClearance) {
  // 12 m x 2.4 m corridor, a 0.5 m box against the lower wall halfway.
  OccupancyGrid grid = EmptyGrid(12.0, 3.4);
  FillBox(&grid, 0.0, 0.0, 12.0, 0.5);
  FillBox(&grid, 0.0, 2.9, 12.0, 3.4);
  FillBox(&grid, 5.75, 0.5, 6.25, 1.3);
  const Esdf esdf(grid);
  const MpcConfig config;
  // One plan past the box from a standing start with a straight-line carrot:
  // the hinge pushes it around.
  MpcPlanner planner(config, &esdf);
  MpcResult r;
  Eigen::Vector3d x(4.0, 1.2, 0.0);
  Eigen::Vector2d v(0.8, 0.0);
  Eigen::Vector2d a(0.0, 0.0);
  for (int k = 0; k < 15; ++k) {  // a few warm-started replans
    r = planner.Plan(x, v, a, {8.0, 1.2, 0.0});
    ASSERT_TRUE(r.ok()) << r.reason;
    x = ExactUnicycle(x, r.velocity, config.dt);
    v = r.velocity;
    a = r.acceleration;
  }
  for (const Eigen::Vector3d& p : r.poses) {
    EXPECT_GE(esdf.Sample(p.x(), p.y()), config.d_os - kClearanceTolerance)
        << p.transpose();
  }
  // And the whole closed-loop run past it, following a reference path that
  // grazes the box.
  const RunStats stats = RunClosedLoop(
      config, esdf, grid, {1.0, 1.2, 0.0}, {11.0, 1.2}, 0.25, 400, true);
  EXPECT_TRUE(stats.reached) << "steps " << stats.steps;
  EXPECT_FALSE(stats.collided);
  EXPECT_GE(stats.min_clearance, config.d_os - kClearanceTolerance);
}

// A warehouse-like map: outer walls, three rows of shelves with aisles, two
// boxes placed in the aisles next to the shortest path.
OccupancyGrid SyntheticWarehouse() { return MakeSyntheticWarehouse(); }

TEST(MpcPlannerTest, ClosedLoopThroughASyntheticWarehouse) {
  const OccupancyGrid grid = SyntheticWarehouse();
  const Esdf esdf(grid);
  const MpcConfig config;
  const RunStats stats = RunClosedLoop(
      config, esdf, grid, {1.5, 1.5, 0.0}, {18.0, 12.5}, 0.25, 800);
  EXPECT_TRUE(stats.reached) << "steps " << stats.steps;
  EXPECT_FALSE(stats.collided) << "min clearance " << stats.min_clearance;
  EXPECT_EQ(stats.failures, 0);
  EXPECT_LE(stats.max_plan_violation, kLimitTolerance);
  // Through the middle aisle, weaving past a box.
  const RunStats stats2 = RunClosedLoop(
      config, esdf, grid, {1.5, 8.2, 0.0}, {18.5, 5.0}, 0.25, 800);
  EXPECT_TRUE(stats2.reached) << "steps " << stats2.steps;
  EXPECT_FALSE(stats2.collided) << "min clearance " << stats2.min_clearance;
  // Both routes again with reference paths that cut the corners at 0.3 m.
  for (const auto& [start, goal] :
       {std::make_pair(Eigen::Vector3d(1.5, 1.5, 0.0),
                       Eigen::Vector2d(18.0, 12.5)),
        std::make_pair(Eigen::Vector3d(1.5, 8.2, 0.0),
                       Eigen::Vector2d(18.5, 5.0))}) {
    const RunStats hug =
        RunClosedLoop(config, esdf, grid, start, goal, 0.25, 800, true);
    EXPECT_TRUE(hug.reached) << "steps " << hug.steps;
    EXPECT_FALSE(hug.collided);
    EXPECT_GE(hug.min_clearance, config.d_os - kClearanceTolerance);
    EXPECT_EQ(hug.failures, 0);
  }
}

// Closed loop on real map_server maps: the project's warehouse (once it is in
// data/maps/) and the shared ROS maps (never copied into the repo). Start and
// goal: the cells of largest clearance in the left and right fifths of the
// free area.
class RealMapClosedLoopTest : public ::testing::TestWithParam<const char*> {};

TEST_P(RealMapClosedLoopTest, ReachesTheGoalWithoutCollision) {
  const std::string yaml = std::string(DYNOJEPP_SOURCE_DIR) + "/" + GetParam();
  if (!std::filesystem::exists(yaml)) GTEST_SKIP() << yaml << " not present";
  const OccupancyGrid grid = LoadOccupancyGrid(yaml);
  const Esdf esdf(grid);
  // Fifths of the columns that hold free cells (maps often have a wide
  // unknown border).
  int c_min = grid.width, c_max = -1;
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      if (grid.At(r, c) == CellState::kFree) {
        c_min = std::min(c_min, c);
        c_max = std::max(c_max, c);
      }
    }
  }
  ASSERT_GE(c_max, c_min);
  const int fifth = (c_max - c_min + 1) / 5;
  Eigen::Vector2d best[2];
  double best_d[2] = {-1, -1};
  for (int r = 0; r < grid.height; ++r) {
    for (int c = c_min; c <= c_max; ++c) {
      const int side = c < c_min + fifth ? 0 : c > c_max - fifth ? 1 : -1;
      if (side < 0) continue;
      const double d = esdf.AtCell(r, c);
      if (d > best_d[side]) {
        best_d[side] = d;
        best[side] = Eigen::Vector2d(grid.CellCenterX(c), grid.CellCenterY(r));
      }
    }
  }
  ASSERT_GT(best_d[0], 0.5);
  ASSERT_GT(best_d[1], 0.5);
  const RunStats stats =
      RunClosedLoop(MpcConfig(),
                    esdf,
                    grid,
                    Eigen::Vector3d(best[0].x(), best[0].y(), 0.0),
                    best[1],
                    0.25,
                    4000);
  EXPECT_TRUE(stats.reached) << "steps " << stats.steps;
  EXPECT_FALSE(stats.collided) << "min clearance " << stats.min_clearance;
}

INSTANTIATE_TEST_SUITE_P(
    Maps,
    RealMapClosedLoopTest,
    ::testing::Values("data/maps/warehouse.yaml",
                      "../shared/data/maps/nav2/depot.yaml",
                      "../shared/data/maps/nav2/tb3_sandbox.yaml",
                      "../shared/data/maps/nav2/warehouse.yaml",
                      "../shared/data/maps/aws_small_warehouse/map.yaml"));

TEST(MpcPlannerTest, AvoidsAPredictedObstacle) {
  const OccupancyGrid grid = EmptyGrid(12.0, 8.0);
  const Esdf esdf(grid);
  const MpcConfig config;
  MpcPlanner planner(config, &esdf);
  // An object standing on the straight line to the goal, slightly off it.
  PredictedObstacle obstacle;
  obstacle.L_e =
      SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(4.0, 4.1, 0.3));
  obstacle.d_ros = 0.8;
  obstacle.motions.assign(config.horizon, SE3d());
  MpcResult r;
  Eigen::Vector3d x(2.0, 4.0, 0.0);
  Eigen::Vector2d v(0.8, 0.0), a(0.0, 0.0);
  double min_range = 1e9;
  for (int k = 0; k < 60; ++k) {
    r = planner.Plan(x, v, a, {7.0, 4.0, 0.0}, false, {obstacle});
    ASSERT_TRUE(r.ok()) << r.reason;
    for (const auto& p : r.poses) {
      min_range =
          std::min(min_range, (p.head<2>() - Eigen::Vector2d(4.0, 4.1)).norm());
    }
    x = ExactUnicycle(x, r.velocity, config.dt);
    v = r.velocity;
    a = r.acceleration;
    min_range =
        std::min(min_range, (x.head<2>() - Eigen::Vector2d(4.0, 4.1)).norm());
  }
  EXPECT_GT(x.x(), 5.0);  // it got past
  EXPECT_GE(min_range, obstacle.d_ros - 0.05);
  // Without the obstacle the plan would go straight through it.
  planner.Reset();
  const MpcResult straight =
      planner.Plan({2.0, 4.0, 0.0}, {0.8, 0}, {0, 0}, {7.0, 4.0, 0.0});
  double straight_min = 1e9;
  for (const auto& p : straight.poses) {
    straight_min = std::min(straight_min,
                            (p.head<2>() - Eigen::Vector2d(4.0, 4.1)).norm());
  }
  EXPECT_LT(straight_min, 0.3);
}

TEST(MpcPlannerTest, CollidingPlanBrakesAndSaysWhy) {
  // Start inside a wall: no plan can be collision free.
  OccupancyGrid grid = EmptyGrid(6.0, 6.0);
  FillBox(&grid, 2.0, 2.0, 4.0, 4.0);
  const Esdf esdf(grid);
  const MpcConfig config;
  MpcPlanner planner(config, &esdf);
  const MpcResult r =
      planner.Plan({3.0, 3.0, 0.0}, {0.6, 0.5}, {0, 0}, {3.5, 3.0, 0.0});
  EXPECT_EQ(r.status, MpcStatus::kCollision);
  EXPECT_THAT(r.reason, HasSubstr("collides"));
  const Eigen::Vector2d brake = BrakingAcceleration(config, {0.6, 0.5});
  EXPECT_EQ(r.acceleration, brake);
  EXPECT_DOUBLE_EQ(brake[0], config.acceleration_min[0]);  // -6 clamped to -1
  EXPECT_DOUBLE_EQ(brake[1], config.acceleration_min[1]);  // -5 clamped to -3
  EXPECT_NEAR(r.velocity[0], 0.6 - 0.1, 1e-12);
  EXPECT_EQ(static_cast<int>(r.poses.size()), config.horizon);
  // The braking roll-out ends at rest.
  EXPECT_NEAR(r.velocities.back().norm(), 0.0, 1e-12);

  // Non-finite input: no solve, zero command.
  const MpcResult bad =
      planner.Plan({NAN, 3.0, 0.0}, {0.6, 0.5}, {0, 0}, {3.5, 3.0, 0.0});
  EXPECT_EQ(bad.status, MpcStatus::kInvalidInput);
  EXPECT_TRUE(bad.acceleration.allFinite());
  EXPECT_TRUE(bad.velocity.allFinite());
}

TEST(MpcPlannerTest, WarmStartReusesTheShiftedPlan) {
  const OccupancyGrid grid = EmptyGrid(12.0, 12.0);
  const Esdf esdf(grid);
  MpcConfig config;
  MpcPlanner planner(config, &esdf);
  const MpcResult first = planner.Plan({2, 2, 0}, {0, 0}, {0, 0}, {4, 4, 0});
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(first.warm_started);
  const Eigen::Vector3d x1 = ExactUnicycle({2, 2, 0}, first.velocity, 0.1);
  const MpcResult second =
      planner.Plan(x1, first.velocity, first.acceleration, {4, 4, 0});
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second.warm_started);
  EXPECT_LE(second.iterations, first.iterations);
  // Far from the previous plan: cold start.
  const MpcResult third = planner.Plan({8, 8, 0}, {0, 0}, {0, 0}, {9, 9, 0});
  EXPECT_FALSE(third.warm_started);
}

// The one warm-start shift (used by MpcPlanner and the joint step).
TEST(MpcPlannerTest, ShiftHorizonMovesEveryBlockOneStep) {
  const int n = 4;
  MpcHorizon previous(n), shifted(n);
  for (int i = 0; i < n; ++i) {
    previous.poses[i] = {1.0 * i, 0.5 * i, 0.1 * i};
    previous.velocities[i] = {0.2 + i, -0.1 * i};
    previous.accelerations[i] = {0.01 * i, 0.02 * i};
  }
  const std::array<double, 3>* address = shifted.poses.data();
  ShiftHorizon(previous, 0.1, &shifted);
  EXPECT_EQ(shifted.poses.data(), address);  // blocks stay where they were
  for (int i = 0; i + 1 < n; ++i) {
    EXPECT_EQ(shifted.poses[i], previous.poses[i + 1]);
    EXPECT_EQ(shifted.velocities[i], previous.velocities[i + 1]);
    EXPECT_EQ(shifted.accelerations[i], previous.accelerations[i + 1]);
  }
  const auto& p = previous.poses[n - 1];
  const auto& v = previous.velocities[n - 1];
  const Eigen::Vector3d expected = UnicyclePropagate(
      Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector2d(v[0], v[1]), 0.1);
  for (int j = 0; j < 3; ++j)
    EXPECT_DOUBLE_EQ(shifted.poses[n - 1][j], expected[j]);
  EXPECT_EQ(shifted.velocities[n - 1], v);
  EXPECT_EQ(shifted.accelerations[n - 1], previous.accelerations[n - 1]);
}

// The joint-problem interface: the current pose as an SE(3) block owned by
// the caller, every factor through a recording AddFactorFn. The plan equals
// the standalone planar one.
TEST(MpcHorizonTest, SE3CurrentPoseAndAddFactorFn) {
  OccupancyGrid grid = EmptyGrid(10.0, 10.0);
  FillBox(&grid, 4.0, 3.0, 4.5, 3.8);
  const Esdf esdf(grid);
  MpcConfig config;
  const Eigen::Vector3d x0(2.0, 3.2, 0.3);
  const Eigen::Vector2d v0(0.4, 0.1), a0(0.2, -0.1);
  const Eigen::Vector3d goal(6.0, 3.5, 0.0);

  MpcPlanner planner(config, &esdf);
  const MpcResult reference = planner.Plan(x0, v0, a0, goal);
  ASSERT_TRUE(reference.ok()) << reference.reason;

  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  double T_world_body[7];
  FromPlanar(x0[0], x0[1], x0[2]).ToArray(T_world_body);
  double v[2] = {v0[0], v0[1]};
  double a[2] = {a0[0], a0[1]};
  problem.AddParameterBlock(T_world_body, 7, SharedSE3Manifold());
  problem.AddParameterBlock(v, 2);
  problem.AddParameterBlock(a, 2);
  problem.SetParameterBlockConstant(T_world_body);
  problem.SetParameterBlockConstant(v);
  problem.SetParameterBlockConstant(a);
  MpcHorizon horizon(config.horizon);
  RollOutConstantVelocity(x0, v0, config.dt, &horizon);
  MpcTask task;
  task.esdf = &esdf;
  task.local_goal = goal;
  std::map<Module, int> owners;
  int touching_pose = 0;
  const AddFactorFn add = [&](Module owner,
                              ceres::CostFunction* cost,
                              ceres::LossFunction* loss,
                              const std::vector<double*>& blocks) {
    ++owners[owner];
    for (double* b : blocks) touching_pose += b == T_world_body;
    return problem.AddResidualBlock(cost, loss, blocks);
  };
  const MpcFactors factors = AddMpcHorizon(
      config, task, {T_world_body, true, v, a}, &horizon, &problem, add);
  const int n = config.horizon;
  // 2 priors, per step motion + 2 limits + cost + const-accel + static, goal.
  EXPECT_EQ(static_cast<int>(factors.all.size()), 2 + 6 * n + 1);
  EXPECT_EQ(owners[Module::kPlanning], 2 + 6 * n + 1);
  EXPECT_EQ(owners.size(), 1u);
  EXPECT_EQ(touching_pose, 1);  // only the first motion model
  EXPECT_EQ(factors.num_motion, n);

  // Solve from the same (cold) initial guess as the standalone planner.
  ceres::Solver::Options options;
  options.linear_solver_type = config.linear_solver;
  options.max_num_iterations = config.max_iterations;
  options.function_tolerance = config.function_tolerance;
  options.gradient_tolerance = config.gradient_tolerance;
  options.parameter_tolerance = config.parameter_tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(horizon.poses[i][j], reference.poses[i][j], 1e-6);
    }
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(
          horizon.accelerations[i][j], reference.accelerations[i][j], 1e-6);
    }
  }
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// A stand-in for estimation: a prior on the SE(3) pose block (translation and
// quaternion vector part), owned by estimation.
struct PosePriorForTest {
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    for (int i = 0; i < 6; ++i) r[i] = pose[i] - T(prior[i]);
    return true;
  }
  double prior[7];
};

// The horizon through a flow-policy-like AddFactorFn that makes every
// planning factor directed with respect to the estimated pose: the pose stays
// at its estimation optimum, while an undirected build lets the plan drag it.
TEST(MpcHorizonTest, DirectedFactorsKeepTheEstimatedPose) {
  const OccupancyGrid grid = EmptyGrid(10.0, 10.0);
  const Esdf esdf(grid);
  MpcConfig config;
  config.horizon = 15;
  // The robot stands still facing +x; the goal is behind it (a pull on the
  // current pose's heading through the first motion model).
  const Eigen::Vector3d x0(3.0, 3.0, 0.0);
  double shift[2];
  for (int directed = 0; directed < 2; ++directed) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    double pose[7];
    FromPlanar(x0[0], x0[1], x0[2]).ToArray(pose);
    auto* prior = new PosePriorForTest;
    std::copy(pose, pose + 7, prior->prior);
    problem.AddParameterBlock(pose, 7, SharedSE3Manifold());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PosePriorForTest, 6, 7>(prior),
        nullptr,
        pose);
    double v[2] = {0.0, 0.0};
    double a[2] = {0.0, 0.0};
    problem.AddParameterBlock(v, 2);
    problem.AddParameterBlock(a, 2);
    problem.SetParameterBlockConstant(v);
    problem.SetParameterBlockConstant(a);
    MpcHorizon horizon(config.horizon);
    RollOutConstantVelocity(x0, Eigen::Vector2d::Zero(), config.dt, &horizon);
    MpcTask task;
    task.esdf = &esdf;
    task.local_goal = Eigen::Vector3d(1.0, 3.5, M_PI);
    const AddFactorFn add = [&](Module owner,
                                ceres::CostFunction* cost,
                                ceres::LossFunction* loss,
                                const std::vector<double*>& blocks) {
      EXPECT_EQ(owner, Module::kPlanning);
      std::vector<int> sources;
      for (size_t i = 0; i < blocks.size(); ++i) {
        if (blocks[i] == pose) sources.push_back(static_cast<int>(i));
      }
      if (directed && !sources.empty()) cost = MakeDirected(cost, sources);
      return problem.AddResidualBlock(cost, loss, blocks);
    };
    AddMpcHorizon(config, task, {pose, true, v, a}, &horizon, &problem, add);
    ceres::Solver::Options options;
    options.max_num_iterations = 200;
    options.use_nonmonotonic_steps = true;  // DESIGN §2: directed merit
    options.function_tolerance = 1e-12;
    options.gradient_tolerance = 1e-12;
    options.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable());
    shift[directed] = 0.0;
    for (int i = 0; i < 6; ++i) {
      shift[directed] =
          std::max(shift[directed], std::abs(pose[i] - prior->prior[i]));
    }
  }
  EXPECT_GT(shift[0], 1e-3);  // undirected: the plan moved the estimate
  EXPECT_LT(shift[1], 1e-9);  // directed: it did not
}

}  // namespace
}  // namespace dynojepp
