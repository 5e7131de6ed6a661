#include "dynojepp/factors/odometry_factor.h"

#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class OdometryFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(OdometryFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d X0 = testing_util::RandomPose(&rng, GetParam());
    const SE3d X1 = testing_util::RandomPose(&rng, GetParam());
    // The measurement is the true motion perturbed at the kind's scale
    // (identity: the residual is exactly zero, the Log's singular point).
    const SE3d Z = X0.inverse() * X1 *
                   SE3d::Exp(0.3 * testing_util::RandomTangent(
                                       &rng, testing_util::Scale(GetParam())));
    std::unique_ptr<ceres::CostFunction> cost(OdometryFactor::Create(
        Z, testing_util::RandomSqrtInfo<6>(&rng, GetParam())));
    testing_util::ExpectJacobiansMatchNumeric(
        *cost,
        {testing_util::PoseArray(X0), testing_util::PoseArray(X1)},
        {true, true});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         OdometryFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// Z is the motion of the body expressed in the previous body frame: a robot
// facing +y that drives 1 m forward has Z = 1 m along its own x axis.
TEST(OdometryFactor, MeasurementIsInPreviousBodyFrame) {
  const Eigen::Quaterniond yaw90(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const SE3d X0(yaw90, Eigen::Vector3d(0, 0, 0));
  const SE3d X1(yaw90, Eigen::Vector3d(0, 1, 0));
  const SE3d Z(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0));
  std::unique_ptr<ceres::CostFunction> cost(
      OdometryFactor::Create(Z, Matrix6d::Identity()));
  double a[7], b[7];
  X0.ToArray(a);
  X1.ToArray(b);
  const double* params[] = {a, b};
  double r[6];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(Eigen::Map<Vector6d>(r).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace dynojepp
