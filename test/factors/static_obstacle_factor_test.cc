#include "dynojepp/factors/static_obstacle_factor.h"

#include <memory>
#include <random>

#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

// 4 m x 3 m room with a 0.5 m box in the middle.
OccupancyGrid Room() {
  OccupancyGrid g;
  g.resolution = 0.05;
  g.width = 80;
  g.height = 60;
  g.cells.assign(g.width * g.height, CellState::kFree);
  for (int r = 25; r < 35; ++r) {
    for (int c = 35; c < 45; ++c) g.At(r, c) = CellState::kOccupied;
  }
  return g;
}

TEST(StaticObstacleFactorTest, HingeOnTheEsdf) {
  const OccupancyGrid g = Room();
  const Esdf esdf(g);
  std::unique_ptr<ceres::CostFunction> cost(
      StaticObstacleFactor::Create(&esdf, 0.4, 2.0));
  // Far from everything: inactive.
  EXPECT_EQ(Residuals(*cost, {{0.8, 0.8, 0.0}})[0], 0.0);
  // Near the box: active, equal to weight * (d_os - esdf).
  const double d = esdf.Sample(1.5, 1.5);
  ASSERT_LT(d, 0.4);
  EXPECT_NEAR(Residuals(*cost, {{1.5, 1.5, 0.3}})[0], 2.0 * (0.4 - d), 1e-12);
}

TEST(StaticObstacleFactorTest, JacobiansMatchNumeric) {
  const OccupancyGrid g = Room();
  const Esdf esdf(g);
  std::unique_ptr<ceres::CostFunction> cost(
      StaticObstacleFactor::Create(&esdf, 0.4, 2.0));
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(-0.2, 4.2);
  std::uniform_real_distribution<double> uy(-0.2, 3.2);
  int active = 0;
  for (int i = 0; i < 100; ++i) {
    const std::vector<double> x = {ux(rng), uy(rng), 0.1};
    // Keep away from the kink of the hinge.
    if (std::abs(esdf.Sample(x[0], x[1]) - 0.4) < 1e-4) continue;
    active += Residuals(*cost, {x})[0] > 0;
    ExpectJacobiansMatchNumeric(*cost, {x}, 1e-5);
  }
  EXPECT_GT(active, 10);
  EXPECT_LT(active, 90);
}

TEST(StaticObstacleMotionFactorTest, UsesTheCentreOfMassAndMatchesNumeric) {
  const OccupancyGrid g = Room();
  const Esdf esdf(g);
  const SE3d L_e(Eigen::Quaterniond::Identity(),
                 Eigen::Vector3d(1.0, 1.0, 0.2));
  std::unique_ptr<ceres::CostFunction> cost(
      StaticObstacleMotionFactor::Create(&esdf, L_e, 0.4, 2.0));
  // H rotates 90 deg about z and translates: CoM = R t_e + t.
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const std::vector<double> H = {2.5, 0.5, 0.0, q.x(), q.y(), q.z(), q.w()};
  const Eigen::Vector3d com =
      q * L_e.translation() + Eigen::Vector3d(2.5, 0.5, 0);
  const double d = esdf.Sample(com.x(), com.y());
  EXPECT_NEAR(Residuals(*cost, {H})[0], d < 0.4 ? 2.0 * (0.4 - d) : 0.0, 1e-12);
  EXPECT_GT(Residuals(*cost, {H})[0], 0.0);
  ExpectJacobiansMatchNumeric(*cost, {H}, 1e-5);
}

}  // namespace
}  // namespace dynojepp
