// MinObjectGap, the plan check against predicted objects (the joint step
// rejects plans that drive into a prediction): hand-computed gaps.
#include <cmath>
#include <limits>
#include <vector>

#include "dynojepp/planning/mpc_planner.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

std::vector<Eigen::Vector3d> StandStill(const Eigen::Vector2d& p, int n) {
  return std::vector<Eigen::Vector3d>(n, Eigen::Vector3d(p.x(), p.y(), 0.0));
}

TEST(PlanObjectGapTest, SmallestSurfaceGapAndWhere) {
  // Robot standing at the origin; object 1 passes at 0.8 m (step 10).
  const std::vector<Eigen::Vector3d> plan = StandStill({0.0, 0.0}, 30);
  PredictedDisc passing;
  passing.radius = 0.2;
  for (int i = 0; i < 30; ++i)
    passing.centres.emplace_back(0.1 * (i - 10), 0.8);
  // Object 0 stays 3 m away.
  PredictedDisc far;
  far.radius = 0.5;
  far.centres.assign(30, Eigen::Vector2d(3.0, 0.0));
  const PlanObjectGap g = MinObjectGap(plan, {far, passing}, 0.3);
  EXPECT_NEAR(g.gap, 0.8 - 0.3 - 0.2, 1e-12);
  EXPECT_EQ(g.step, 10);
  EXPECT_EQ(g.object, 1);
  // Only object 0: 3 - 0.3 - 0.5.
  EXPECT_NEAR(MinObjectGap(plan, {far}, 0.3).gap, 2.2, 1e-12);
  EXPECT_TRUE(std::isinf(MinObjectGap(plan, {}, 0.3).gap));
}

TEST(PlanObjectGapTest, HalfwaySamplesAndTheStepLimit) {
  // An object jumping across the robot between steps 3 and 4 (1 m either
  // side): at the plan times the gap is 1 - 0.6, halfway it is -0.6.
  const std::vector<Eigen::Vector3d> plan = StandStill({1.0, 0.0}, 10);
  PredictedDisc crossing;
  crossing.radius = 0.3;
  for (int i = 0; i < 10; ++i)
    crossing.centres.emplace_back(1.0, i <= 3 ? 1.0 : -1.0);
  const PlanObjectGap g = MinObjectGap(plan, {crossing}, 0.3);
  EXPECT_NEAR(g.gap, -0.6, 1e-12);
  EXPECT_EQ(g.step, 3);
  // Checking only x_{k+1..k+3}: the crossing is not seen.
  EXPECT_NEAR(MinObjectGap(plan, {crossing}, 0.3, 3).gap, 0.4, 1e-12);
  // A shorter prediction limits the check too.
  crossing.centres.resize(4);
  EXPECT_NEAR(MinObjectGap(plan, {crossing}, 0.3).gap, 0.4, 1e-12);
}

TEST(PlanObjectGapTest, NonFiniteIsACollision) {
  std::vector<Eigen::Vector3d> plan = StandStill({0.0, 0.0}, 5);
  plan[2].x() = std::numeric_limits<double>::quiet_NaN();
  PredictedDisc o;
  o.radius = 0.3;
  o.centres.assign(5, Eigen::Vector2d(5.0, 5.0));
  const PlanObjectGap g = MinObjectGap(plan, {o}, 0.3);
  EXPECT_EQ(g.gap, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(g.object, 0);
}

}  // namespace
}  // namespace dynojepp
