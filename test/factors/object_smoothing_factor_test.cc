#include "dynojepp/factors/object_smoothing_factor.h"

#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class ObjectSmoothingFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(ObjectSmoothingFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(14);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d L_e = testing_util::RandomPose(&rng, GetParam());
    const SE3d H0 = testing_util::RandomPose(&rng, GetParam());
    // Random states stay away from the rotation angle pi of the residual,
    // where Log (any SO(3) log) is not differentiable.
    const double s = GetParam() == StateKind::kRandom ? 0.3 : 1.0;
    const SE3d H1 =
        H0 * SE3d::Exp(s * testing_util::RandomTangent(
                               &rng, testing_util::Scale(GetParam())));
    const SE3d H2 =
        H1 * SE3d::Exp(s * testing_util::RandomTangent(
                               &rng, testing_util::Scale(GetParam())));
    std::unique_ptr<ceres::CostFunction> cost(ObjectSmoothingFactor::Create(
        L_e, testing_util::RandomSqrtInfo<6>(&rng, GetParam())));
    testing_util::ExpectJacobiansMatchNumeric(*cost,
                                              {testing_util::PoseArray(H0),
                                               testing_util::PoseArray(H1),
                                               testing_util::PoseArray(H2)},
                                              {true, true, true});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         ObjectSmoothingFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// Constant body-frame velocity (a turning object: L_k = L_0 V^k) has zero
// residual for any L_e, whereas a change of speed does not.
TEST(ObjectSmoothingFactor, ZeroForConstantBodyVelocity) {
  Vector6d v;
  v << 0.5, 0.1, 0.0, 0.0, 0.0, 0.3;
  const SE3d V = SE3d::Exp(v);
  const SE3d L_e(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(3, -2, 0.5));
  // L_k = H_k L_e with L_k = L_e V^k, hence H_k = L_e V^k L_e^{-1}.
  double h[3][7];
  SE3d L = L_e;
  for (int k = 0; k < 3; ++k) {
    (L * L_e.inverse()).ToArray(h[k]);
    L = L * V;
  }
  std::unique_ptr<ceres::CostFunction> cost(
      ObjectSmoothingFactor::Create(L_e, Matrix6d::Identity()));
  const double* params[] = {h[0], h[1], h[2]};
  double r[6];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(Eigen::Map<Vector6d>(r).norm(), 0.0, 1e-12);

  // Twice the speed in the last step: the residual is Log(V).
  (L_e * V * V * V * L_e.inverse()).ToArray(h[2]);
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR((Eigen::Map<Vector6d>(r) - v).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace dynojepp
