#include "dynojepp/factors/pose_prior_factor.h"

#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class PosePriorFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(PosePriorFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d X = testing_util::RandomPose(&rng, GetParam());
    // The residual's rotation stays below pi (Log is not differentiable there).
    const SE3d Z =
        X * SE3d::Exp(0.3 * testing_util::RandomTangent(
                                &rng, testing_util::Scale(GetParam())));
    std::unique_ptr<ceres::CostFunction> cost(PosePriorFactor::Create(
        Z, testing_util::RandomSqrtInfo<6>(&rng, GetParam())));
    testing_util::ExpectJacobiansMatchNumeric(
        *cost, {testing_util::PoseArray(X)}, {true});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         PosePriorFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

TEST(PosePriorFactor, ResidualIsRightTangent) {
  Vector6d xi;
  xi << 0.1, -0.2, 0.3, 0.05, -0.02, 0.4;
  const SE3d Z(
      Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX())),
      Eigen::Vector3d(1, 2, 3));
  std::unique_ptr<ceres::CostFunction> cost(
      PosePriorFactor::Create(Z, Matrix6d::Identity()));
  double x[7];
  (Z * SE3d::Exp(xi)).ToArray(x);
  const double* params[] = {x};
  double r[6];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR((Eigen::Map<Vector6d>(r) - xi).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace dynojepp
