#include "dynojepp/factors/global_pose_factor.h"

#include <cmath>
#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class GlobalPoseFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(GlobalPoseFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(16);
  for (int trial = 0; trial < 5; ++trial) {
    // Yaw is singular when the body x axis is vertical; robots stay far from
    // that, so random states get any yaw and a roll/pitch below ~0.3 rad.
    Vector6d xi =
        testing_util::RandomTangent(&rng, testing_util::Scale(GetParam()));
    if (GetParam() == StateKind::kRandom) xi.segment<2>(3) *= 0.3;
    const SE3d X = SE3d::Exp(xi);
    const Eigen::Vector3d p =
        X.translation() + testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Matrix3d S = testing_util::RandomSqrtInfo<3>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> position(
        GlobalPoseFactor::CreatePosition(p, S));
    testing_util::ExpectJacobiansMatchNumeric(
        *position, {testing_util::PoseArray(X)}, {true});
    std::unique_ptr<ceres::CostFunction> with_yaw(
        GlobalPoseFactor::CreatePositionYaw(p, S, 0.3 * trial, 0.05));
    testing_util::ExpectJacobiansMatchNumeric(
        *with_yaw, {testing_util::PoseArray(X)}, {true});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         GlobalPoseFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// The yaw difference is wrapped: 179 deg measured, 179 deg... -179 deg
// estimated is a 2 deg error, not 358 deg.
TEST(GlobalPoseFactor, YawResidualIsWrapped) {
  const double deg = M_PI / 180.0;
  const SE3d X(Eigen::Quaterniond(
                   Eigen::AngleAxisd(-179 * deg, Eigen::Vector3d::UnitZ())),
               Eigen::Vector3d(1, 2, 3));
  std::unique_ptr<ceres::CostFunction> cost(GlobalPoseFactor::CreatePositionYaw(
      Eigen::Vector3d(1, 2, 3), Eigen::Matrix3d::Identity(), 179 * deg, 1.0));
  double x[7];
  X.ToArray(x);
  const double* params[] = {x};
  double r[4];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[3], 2 * deg, 1e-12);
}

}  // namespace
}  // namespace dynojepp
