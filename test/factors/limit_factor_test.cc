#include "dynojepp/factors/limit_factor.h"

#include <memory>

#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

TEST(LimitFactorTest, OneSidedHingesPerBound) {
  std::unique_ptr<ceres::CostFunction> cost(LimitFactor::Create(
      Eigen::Vector2d(-0.2, -1.0), Eigen::Vector2d(1.0, 1.5), 3.0));
  EXPECT_EQ(Residuals(*cost, {{0.5, 0.0}}).norm(), 0.0);
  Eigen::VectorXd r = Residuals(*cost, {{1.25, -1.5}});
  EXPECT_DOUBLE_EQ(r[0], 3.0 * 0.25);
  EXPECT_DOUBLE_EQ(r[1], 0.0);
  EXPECT_DOUBLE_EQ(r[2], 0.0);
  EXPECT_DOUBLE_EQ(r[3], 3.0 * 0.5);
  r = Residuals(*cost, {{-0.5, 2.0}});
  EXPECT_DOUBLE_EQ(r[0], 0.0);
  EXPECT_DOUBLE_EQ(r[1], 3.0 * 0.3);
  EXPECT_DOUBLE_EQ(r[2], 3.0 * 0.5);
  EXPECT_DOUBLE_EQ(r[3], 0.0);
}

TEST(LimitFactorTest, JacobiansActiveAndInactive) {
  std::unique_ptr<ceres::CostFunction> cost(LimitFactor::Create(
      Eigen::Vector2d(-0.2, -1.0), Eigen::Vector2d(1.0, 1.5), 3.0));
  for (const auto& u : std::vector<std::vector<double>>{
           {0.5, 0.0}, {1.25, -1.5}, {-0.5, 2.0}, {3.0, 0.3}}) {
    ExpectJacobiansMatchNumeric(*cost, {u});
  }
}

}  // namespace
}  // namespace dynojepp
