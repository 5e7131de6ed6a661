#include "dynojepp/factors/dynamic_obstacle_factor.h"

#include <memory>
#include <random>

#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

std::vector<double> RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(u(*rng), u(*rng), u(*rng), u(*rng)).normalized();
  return {u(*rng), u(*rng), u(*rng), q.x(), q.y(), q.z(), q.w()};
}

TEST(DynamicObstacleFactorTest, HingeOnTheGroundPlaneRange) {
  const SE3d L_e(Eigen::Quaterniond::Identity(),
                 Eigen::Vector3d(0.5, 0.0, 0.3));
  std::unique_ptr<ceres::CostFunction> cost(
      DynamicObstacleFactor::Create(L_e, 1.0, 2.0));
  // H = identity: the object's CoM is at (0.5, 0, 0.3); z does not count.
  const std::vector<double> H = {0, 0, 0, 0, 0, 0, 1};
  EXPECT_NEAR(Residuals(*cost, {{0.5, 0.6, 0.0}, H})[0], 2.0 * 0.4, 1e-9);
  EXPECT_EQ(Residuals(*cost, {{0.5, 1.1, 0.0}, H})[0], 0.0);
  // Translated 90-degree yaw: CoM = (3, 2) + R (0.5, 0) = (3, 2.5).
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const std::vector<double> H2 = {3, 2, 7, q.x(), q.y(), q.z(), q.w()};
  EXPECT_NEAR(Residuals(*cost, {{3.0, 2.2, 1.0}, H2})[0], 2.0 * 0.7, 1e-9);
}

TEST(DynamicObstacleFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const SE3d L_e(Eigen::Quaterniond::Identity(),
                 Eigen::Vector3d(0.3, -0.2, 0.1));
  std::unique_ptr<ceres::CostFunction> cost(
      DynamicObstacleFactor::Create(L_e, 1.2, 2.0));
  int active = 0;
  for (int i = 0; i < 60; ++i) {
    const std::vector<double> x = {u(rng), u(rng), u(rng)};
    const std::vector<double> H = RandomPose(&rng);
    active += Residuals(*cost, {x, H})[0] > 0;
    ExpectJacobiansMatchNumeric(*cost, {x, H}, 1e-5);
  }
  EXPECT_GT(active, 10);
  EXPECT_LT(active, 55);
}

}  // namespace
}  // namespace dynojepp
