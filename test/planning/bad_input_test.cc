// The planners with poses outside the map (mpc_planner_test.cc covers NaN
// state and a start inside a wall, global_planner_test.cc invalid starts and
// goals): the MPC returns a braking command that says why, never a plan
// that drives on from nowhere, and it terminates however far away the pose.
#include <cmath>
#include <limits>

#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/planning/mpc_planner.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(PlanningBadInput, MpcFromOutsideTheMapBrakes) {
  const OccupancyGrid grid = MakeEmptyGrid(6.0, 6.0);
  const Esdf esdf(grid);
  MpcConfig config;
  config.horizon = 10;
  MpcPlanner planner(config, &esdf);
  const Eigen::Vector2d v(0.5, 0.0);
  const MpcResult inside = planner.Plan({3.0, 3.0, 0.0}, v, {0, 0}, {4, 3, 0});
  ASSERT_TRUE(inside.ok()) << inside.reason;
  for (const Eigen::Vector3d& pose : {Eigen::Vector3d(-2.0, 3.0, 0.0),
                                      Eigen::Vector3d(3.0, 50.0, 1.0),
                                      Eigen::Vector3d(1e300, 3.0, 0.0)}) {
    SCOPED_TRACE(pose.transpose());
    planner.Reset();
    const MpcResult r = planner.Plan(pose, v, {0, 0}, {4.0, 3.0, 0.0});
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.status, MpcStatus::kOk);
    EXPECT_FALSE(r.reason.empty());
    EXPECT_TRUE(r.acceleration.allFinite());
    EXPECT_EQ(r.acceleration, BrakingAcceleration(config, v));
  }
  // A local goal outside the map: the plan may head for it but never leaves
  // free space (it stops at the wall) or brakes.
  planner.Reset();
  const MpcResult far_goal =
      planner.Plan({3.0, 3.0, 0.0}, v, {0, 0}, {1e6, 3.0, 0.0});
  EXPECT_TRUE(far_goal.acceleration.allFinite());
  if (far_goal.ok()) {
    for (const Eigen::Vector3d& p : far_goal.poses) {
      EXPECT_FALSE(grid.IsOccupiedAt(p.x(), p.y())) << p.transpose();
    }
  }
}

TEST(PlanningBadInput, GlobalPlannerFarOutsideTheMapTerminates) {
  const OccupancyGrid grid = MakeEmptyGrid(6.0, 6.0);
  const Esdf esdf(grid);
  const GlobalPlanner planner(&esdf);
  for (double far : {-1e300, 1e12, std::numeric_limits<double>::infinity()}) {
    const GlobalPlanResult r = planner.Plan({far, 3.0}, {3.0, 3.0});
    EXPECT_FALSE(r.ok) << far;
    EXPECT_FALSE(r.message.empty());
    EXPECT_FALSE(planner.Plan({3.0, 3.0}, {3.0, far}).ok) << far;
  }
}

}  // namespace
}  // namespace dynojepp
