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

// The analytic cost is the autodiff functor's exact derivative: the same
// residual and ambient Jacobians to round-off, in and out of the hinge, for
// unit and non-unit quaternions (Ceres differentiates the ambient block).
TEST(DynamicObstacleFactorTest, AnalyticMatchesAutoDiff) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int active = 0;
  for (int i = 0; i < 80; ++i) {
    const SE3d L_e(Eigen::Quaterniond::UnitRandom(),
                   Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.4);
    std::unique_ptr<ceres::CostFunction> analytic(
        DynamicObstacleFactor::Create(L_e, 1.2, 2.0));
    std::unique_ptr<ceres::CostFunction> autodiff(
        DynamicObstacleFactor::CreateAutoDiff(L_e, 1.2, 2.0));
    std::vector<double> x = {u(rng), u(rng), u(rng)};
    std::vector<double> H = RandomPose(&rng);
    if (i % 2 == 1) {
      for (int k = 3; k < 7; ++k) H[k] *= 1.3;  // off the unit sphere
    }
    const double* params[] = {x.data(), H.data()};
    double ra = 0.0, rb = 0.0;
    double Ja0[3], Ja1[7], Jb0[3], Jb1[7];
    double* ja[] = {Ja0, Ja1};
    double* jb[] = {Jb0, Jb1};
    ASSERT_TRUE(analytic->Evaluate(params, &ra, ja));
    ASSERT_TRUE(autodiff->Evaluate(params, &rb, jb));
    active += rb > 0.0;
    EXPECT_NEAR(ra, rb, 1e-12 * (1.0 + std::abs(rb))) << i;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(Ja0[k], Jb0[k], 1e-12) << i;
    for (int k = 0; k < 7; ++k) EXPECT_NEAR(Ja1[k], Jb1[k], 1e-12) << i;
    // The residual alone and one block's Jacobian alone (a source block's
    // is not requested under `directed`).
    double rc = -1.0;
    ASSERT_TRUE(analytic->Evaluate(params, &rc, nullptr));
    EXPECT_EQ(rc, ra);
    double Jc0[3];
    double* jc[] = {Jc0, nullptr};
    ASSERT_TRUE(analytic->Evaluate(params, &rc, jc));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(Jc0[k], Ja0[k]);
  }
  EXPECT_GT(active, 10);
  EXPECT_LT(active, 70);
}

}  // namespace
}  // namespace dynojepp
