#include "dynojepp/factors/hybrid_motion_factor.h"

#include <memory>
#include <random>

#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

class HybridMotionFactorTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(HybridMotionFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d X = testing_util::RandomPose(&rng, GetParam());
    const SE3d H = testing_util::RandomPose(&rng, GetParam());
    const SE3d L_e = testing_util::RandomPose(&rng, GetParam());
    const Eigen::Vector3d m = testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Vector3d z = X.inverse() * (H * (L_e * m)) +
                              testing_util::RandomPoint(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> cost(HybridMotionFactor::Create(
        z, testing_util::RandomSqrtInfo<3>(&rng, GetParam()), L_e));
    testing_util::ExpectJacobiansMatchNumeric(*cost,
                                              {testing_util::PoseArray(X),
                                               testing_util::PoseArray(H),
                                               {m.x(), m.y(), m.z()}},
                                              {true, true, false});
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         HybridMotionFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// A point fixed on a translating object: m_world = H L_e m_object.
TEST(HybridMotionFactor, ResidualFollowsObjectMotion) {
  const SE3d L_e(Eigen::Quaterniond::Identity(), Eigen::Vector3d(5, 0, 0));
  const SE3d H(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(0, 1, 0));
  const Eigen::Vector3d m_object(1, 0, 0);  // world (6, 0, 0) at the keyframe
  // H * (6, 0, 0) = Rz(90)(6, 0, 0) + (0, 1, 0) = (0, 7, 0); robot at origin.
  std::unique_ptr<ceres::CostFunction> cost(HybridMotionFactor::Create(
      Eigen::Vector3d(0, 7, 0), Eigen::Matrix3d::Identity(), L_e));
  double pose[7], motion[7];
  SE3d().ToArray(pose);
  H.ToArray(motion);
  const double* params[] = {pose, motion, m_object.data()};
  double r[3];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(Eigen::Vector3d(r[0], r[1], r[2]).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace dynojepp
