#include "dynojepp/factors/acceleration_cost_factor.h"

#include <memory>

#include "dynojepp/factors/constant_acceleration_factor.h"
#include "dynojepp/factors/velocity_prior_factor.h"
#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

TEST(AccelerationCostFactorTest, ValueAndJacobian) {
  std::unique_ptr<ceres::CostFunction> cost(
      AccelerationCostFactor::Create(Eigen::Vector2d(2.0, 0.5)));
  const Eigen::VectorXd r = Residuals(*cost, {{0.3, -4.0}});
  EXPECT_DOUBLE_EQ(r[0], 0.6);
  EXPECT_DOUBLE_EQ(r[1], -2.0);
  ExpectJacobiansMatchNumeric(*cost, {{0.3, -4.0}});
}

TEST(ConstantAccelerationFactorTest, ValueAndJacobian) {
  std::unique_ptr<ceres::CostFunction> cost(
      ConstantAccelerationFactor::Create(Eigen::Vector2d(2.0, 0.5)));
  const Eigen::VectorXd r = Residuals(*cost, {{1.0, 1.0}, {0.3, -4.0}});
  EXPECT_DOUBLE_EQ(r[0], 2.0 * (0.3 - 1.0));
  EXPECT_DOUBLE_EQ(r[1], 0.5 * (-4.0 - 1.0));
  ExpectJacobiansMatchNumeric(*cost, {{1.0, 1.0}, {0.3, -4.0}});
}

TEST(VelocityPriorFactorTest, ValueAndJacobian) {
  std::unique_ptr<ceres::CostFunction> cost(VelocityPriorFactor::Create(
      Eigen::Vector2d(0.5, -0.25), Eigen::Vector2d(10.0, 20.0)));
  const Eigen::VectorXd r = Residuals(*cost, {{0.6, -0.25}});
  EXPECT_NEAR(r[0], 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(r[1], 0.0);
  ExpectJacobiansMatchNumeric(*cost, {{0.6, -0.25}});
}

}  // namespace
}  // namespace dynojepp
