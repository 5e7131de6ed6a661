#include "dynojepp/factors/goal_factor.h"

#include <cmath>
#include <memory>

#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

TEST(GoalFactorTest, ResidualInTheGoalFrame) {
  // Goal at (1, 2) facing +y; the pose 0.5 to the goal's left (-x world).
  std::unique_ptr<ceres::CostFunction> cost(GoalFactor::Create(
      Eigen::Vector3d(1.0, 2.0, M_PI / 2), Eigen::Vector3d(1.0, 1.0, 2.0)));
  const Eigen::VectorXd r = Residuals(*cost, {{0.5, 2.0, M_PI / 2 + 0.1}});
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], 0.5, 1e-12);
  EXPECT_NEAR(r[2], 0.2, 1e-12);
}

TEST(GoalFactorTest, WrapsTheHeadingAndMatchesNumeric) {
  std::unique_ptr<ceres::CostFunction> cost(GoalFactor::Create(
      Eigen::Vector3d(1.0, 2.0, M_PI - 0.05), Eigen::Vector3d(1.0, 3.0, 2.0)));
  const Eigen::VectorXd r = Residuals(*cost, {{1.0, 2.0, -M_PI + 0.05}});
  EXPECT_NEAR(r[2], 2.0 * 0.1, 1e-12);
  for (const auto& x : std::vector<std::vector<double>>{
           {1.0, 2.0, -M_PI + 0.05}, {-3.0, 0.7, 2.5}, {1.0, 2.0, M_PI}}) {
    ExpectJacobiansMatchNumeric(*cost, {x});
  }
}

}  // namespace
}  // namespace dynojepp
