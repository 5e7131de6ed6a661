#include "dynojepp/factors/static_point_factor.h"

#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class StaticPointFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(StaticPointFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d X = testing_util::RandomPose(&rng, GetParam());
    const Eigen::Vector3d m = testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Vector3d z =
        X.inverse() * m + testing_util::RandomPoint(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> cost(StaticPointFactor::Create(
        z, testing_util::RandomSqrtInfo<3>(&rng, GetParam())));
    testing_util::ExpectJacobiansMatchNumeric(
        *cost,
        {testing_util::PoseArray(X), {m.x(), m.y(), m.z()}},
        {true, false});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         StaticPointFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// The residual is zero exactly when z is the point in the body frame of X
// (X = T_world_body maps body coordinates into the world).
TEST(StaticPointFactor, ResidualIsPointInBodyFrame) {
  const SE3d X(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(1, 2, 0));
  // The body x axis points along world +y: a point 3 m ahead of the robot is
  // at world (1, 5, 0).
  const Eigen::Vector3d m_world(1, 5, 0);
  const Eigen::Vector3d z_body(3, 0, 0);
  std::unique_ptr<ceres::CostFunction> cost(
      StaticPointFactor::Create(z_body, 2.0 * Eigen::Matrix3d::Identity()));
  double pose[7];
  X.ToArray(pose);
  const double* params[] = {pose, m_world.data()};
  double r[3];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(Eigen::Vector3d(r[0], r[1], r[2]).norm(), 0.0, 1e-12);
  const Eigen::Vector3d off(1, 5, 1);  // 1 m above: z_body error (0, 0, 1)
  const double* params_off[] = {pose, off.data()};
  ASSERT_TRUE(cost->Evaluate(params_off, r, nullptr));
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], 2.0, 1e-12);  // sqrt_info applied
}

}  // namespace
}  // namespace dynojepp
