#include "dynojepp/prediction/turn_end_smoothing_factor.h"

#include <memory>
#include <random>

#include "../factors/estimation_jacobian_check.h"
#include "dynojepp/factors/object_smoothing_factor.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::StateKind;

// An independent evaluation of the residual with 4x4 homogeneous matrices:
// D = (R, s) -> S(D) = (I, R^T s), r = sqrt_info * Log(S(D_{k-1})^{-1} D_k).
Vector6d ReferenceResidual(const SE3d& L_e,
                           const Matrix6d& sqrt_info,
                           const SE3d& H0,
                           const SE3d& H1,
                           const SE3d& H2) {
  auto matrix = [](const SE3d& T) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = T.rotation().normalized().toRotationMatrix();
    M.topRightCorner<3, 1>() = T.translation();
    return M;
  };
  const Eigen::Matrix4d E = matrix(L_e);
  const Eigen::Matrix4d L0 = matrix(H0) * E, L1 = matrix(H1) * E,
                        L2 = matrix(H2) * E;
  const Eigen::Matrix4d D1 = L0.inverse() * L1;
  const Eigen::Matrix4d D2 = L1.inverse() * L2;
  Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
  S.topRightCorner<3, 1>() =
      D1.topLeftCorner<3, 3>().transpose() * D1.topRightCorner<3, 1>();
  const Eigen::Matrix4d E2 = S.inverse() * D2;
  const SE3d E2_se3(
      Eigen::Quaterniond(Eigen::Matrix3d(E2.topLeftCorner<3, 3>())),
      E2.topRightCorner<3, 1>());
  return sqrt_info * E2_se3.Log();
}

class TurnEndSmoothingFactorTest : public ::testing::TestWithParam<StateKind> {
};

TEST_P(TurnEndSmoothingFactorTest, JacobiansAndResidualMatchReferences) {
  std::mt19937 rng(61);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d L_e = testing_util::RandomPose(&rng, GetParam());
    const SE3d H0 = testing_util::RandomPose(&rng, GetParam());
    // Random states stay away from the rotation angle pi of the residual.
    const double s = GetParam() == StateKind::kRandom ? 0.3 : 1.0;
    const SE3d H1 =
        H0 * SE3d::Exp(s * testing_util::RandomTangent(
                               &rng, testing_util::Scale(GetParam())));
    const SE3d H2 =
        H1 * SE3d::Exp(s * testing_util::RandomTangent(
                               &rng, testing_util::Scale(GetParam())));
    const Matrix6d sqrt_info =
        testing_util::RandomSqrtInfo<6>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> cost(
        TurnEndSmoothingFactor::Create(L_e, sqrt_info));
    const std::vector<double> b0 = testing_util::PoseArray(H0),
                              b1 = testing_util::PoseArray(H1),
                              b2 = testing_util::PoseArray(H2);
    testing_util::ExpectJacobiansMatchNumeric(
        *cost, {b0, b1, b2}, {true, true, true});
    const double* params[] = {b0.data(), b1.data(), b2.data()};
    Vector6d r;
    ASSERT_TRUE(cost->Evaluate(params, r.data(), nullptr));
    const Vector6d ref = ReferenceResidual(L_e, sqrt_info, H0, H1, H2);
    EXPECT_LT((r - ref).norm(), 1e-9 * (1.0 + ref.norm()))
        << r.transpose() << " vs " << ref.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         TurnEndSmoothingFactorTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// Zero for a turning step followed by the straightened one (same world
// displacement, no rotation); the constant-twist continuation, which the
// ordinary smoothing factor accepts, has the turn rate as residual.
TEST(TurnEndSmoothingFactor, ZeroWhenTheTurnEnds) {
  Vector6d v;
  v << 0.06, 0.0, 0.0, 0.0, 0.0, -0.12;
  const SE3d V = SE3d::Exp(v);
  const SE3d L_e(Eigen::Quaterniond::Identity(), Eigen::Vector3d(11, 7, 0.3));
  const SE3d L0 = L_e * SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(
                                 -2.5, Eigen::Vector3d::UnitZ())),
                             Eigen::Vector3d::Zero());
  const SE3d L1 = L0 * V;
  const SE3d L2 = L1 * StraightenedIncrement(V);
  // The straightened step repeats the world displacement of the last one.
  EXPECT_LT(((L2.translation() - L1.translation()) -
             (L1.translation() - L0.translation()))
                .norm(),
            1e-12);
  double h[3][7];
  (L0 * L_e.inverse()).ToArray(h[0]);
  (L1 * L_e.inverse()).ToArray(h[1]);
  (L2 * L_e.inverse()).ToArray(h[2]);
  std::unique_ptr<ceres::CostFunction> turn_end(
      TurnEndSmoothingFactor::Create(L_e, Matrix6d::Identity()));
  std::unique_ptr<ceres::CostFunction> smoothing(
      ObjectSmoothingFactor::Create(L_e, Matrix6d::Identity()));
  const double* params[] = {h[0], h[1], h[2]};
  Vector6d r;
  ASSERT_TRUE(turn_end->Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  (L1 * V * L_e.inverse()).ToArray(h[2]);
  ASSERT_TRUE(turn_end->Evaluate(params, r.data(), nullptr));
  EXPECT_NEAR(r[5], -0.12, 1e-9);
  ASSERT_TRUE(smoothing->Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
}

// Without rotation in D_{k-1} it is the paper's smoothing factor.
TEST(TurnEndSmoothingFactor, EqualsObjectSmoothingWithoutTurn) {
  std::mt19937 rng(5);
  const SE3d L_e = testing_util::RandomPose(&rng, StateKind::kRandom);
  const SE3d H0 = testing_util::RandomPose(&rng, StateKind::kRandom);
  Vector6d v = Vector6d::Zero();
  v.head<3>() << 0.07, -0.02, 0.01;
  // H1 = L1 L_e^{-1} with L1 = L0 Exp(v) (no rotation).
  const SE3d H1 = H0 * L_e * SE3d::Exp(v) * L_e.inverse();
  const SE3d H2 = H1 * SE3d::Exp(0.1 * testing_util::RandomTangent(&rng, 1.0));
  const Matrix6d sqrt_info =
      testing_util::RandomSqrtInfo<6>(&rng, StateKind::kRandom);
  std::unique_ptr<ceres::CostFunction> turn_end(
      TurnEndSmoothingFactor::Create(L_e, sqrt_info));
  std::unique_ptr<ceres::CostFunction> smoothing(
      ObjectSmoothingFactor::Create(L_e, sqrt_info));
  const std::vector<double> b0 = testing_util::PoseArray(H0),
                            b1 = testing_util::PoseArray(H1),
                            b2 = testing_util::PoseArray(H2);
  const double* params[] = {b0.data(), b1.data(), b2.data()};
  Vector6d r_turn_end, r_smoothing;
  ASSERT_TRUE(turn_end->Evaluate(params, r_turn_end.data(), nullptr));
  ASSERT_TRUE(smoothing->Evaluate(params, r_smoothing.data(), nullptr));
  EXPECT_GT(r_smoothing.norm(), 1e-3);
  EXPECT_LT((r_turn_end - r_smoothing).norm(), 1e-10);
}

}  // namespace
}  // namespace dynojepp
