// The analytic Jacobians of the hot estimation factors (issue #8) against the
// autodiff reference of the same functor: residuals equal and Jacobians equal
// in the tangent space of the pose blocks (J * PlusJacobian), at identity,
// near-identity (1e-8) and random states. Numeric checks of Create() are in
// each factor's own test.
#include <memory>
#include <random>
#include <vector>

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/factors/hybrid_motion_factor.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/factors/odometry_factor.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/tangent_jacobians.h"
#include "estimation_jacobian_check.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using testing_util::MatrixRM;
using testing_util::StateKind;

// Max |a - b| / (1 + max|b|) over residuals and tangent Jacobians (J *
// PlusJacobian). With `tangent` (a's TangentJacobians), a's Jacobians are
// its tangent-space ones instead, compared as they are.
double CompareCosts(const ceres::CostFunction& a,
                    const ceres::CostFunction& b,
                    std::vector<std::vector<double>> blocks,
                    const std::vector<bool>& is_pose,
                    const TangentJacobians* tangent = nullptr) {
  const int n_res = b.num_residuals();
  EXPECT_EQ(a.num_residuals(), n_res);
  EXPECT_EQ(a.parameter_block_sizes(), b.parameter_block_sizes());
  std::vector<const double*> params;
  for (auto& blk : blocks) params.push_back(blk.data());
  std::vector<double> ra(n_res), rb(n_res);
  std::vector<MatrixRM> Ja(blocks.size()), Jb(blocks.size());
  std::vector<double*> pa, pb;
  for (size_t i = 0; i < blocks.size(); ++i) {
    const int ambient = static_cast<int>(blocks[i].size());
    const int tangent_size = is_pose[i] ? 6 : ambient;
    if (tangent != nullptr) {
      EXPECT_EQ(tangent->TangentSize(static_cast<int>(i)), tangent_size) << i;
    }
    Ja[i].resize(n_res, tangent != nullptr ? tangent_size : ambient);
    Jb[i].resize(n_res, ambient);
    pa.push_back(Ja[i].data());
    pb.push_back(Jb[i].data());
  }
  EXPECT_TRUE(
      tangent != nullptr
          ? tangent->EvaluateTangent(params.data(), ra.data(), pa.data())
          : a.Evaluate(params.data(), ra.data(), pa.data()));
  EXPECT_TRUE(b.Evaluate(params.data(), rb.data(), pb.data()));
  double worst = 0.0;
  double rscale = 1.0;
  for (int r = 0; r < n_res; ++r) rscale = std::max(rscale, std::abs(rb[r]));
  for (int r = 0; r < n_res; ++r)
    worst = std::max(worst, std::abs(ra[r] - rb[r]) / rscale);
  for (size_t i = 0; i < blocks.size(); ++i) {
    const int ambient = static_cast<int>(blocks[i].size());
    const int tangent_size = is_pose[i] ? 6 : ambient;
    MatrixRM P = MatrixRM::Identity(ambient, tangent_size);
    if (is_pose[i])
      SharedSE3Manifold()->PlusJacobian(blocks[i].data(), P.data());
    const MatrixRM A = tangent != nullptr ? Ja[i] : MatrixRM(Ja[i] * P);
    const MatrixRM B = Jb[i] * P;
    EXPECT_TRUE(A.allFinite());
    const double err =
        (A - B).cwiseAbs().maxCoeff() / (1.0 + B.cwiseAbs().maxCoeff());
    EXPECT_LT(err, 1e-12) << "block " << i << "\nanalytic\n"
                          << A << "\nautodiff\n"
                          << B;
    worst = std::max(worst, err);
  }
  return worst;
}

class AnalyticJacobianTest : public ::testing::TestWithParam<StateKind> {};

TEST_P(AnalyticJacobianTest, StaticPointMatchesAutoDiff) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3d X = testing_util::RandomPose(&rng, GetParam());
    const Eigen::Vector3d m = testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Vector3d z =
        X.inverse() * m + testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Matrix3d S = testing_util::RandomSqrtInfo<3>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> analytic(
        StaticPointFactor::Create(z, S));
    std::unique_ptr<ceres::CostFunction> autodiff(
        StaticPointFactor::CreateAutoDiff(z, S));
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(X), {m.x(), m.y(), m.z()}},
                           {true, false}),
              1e-12);
    const auto* tangent = dynamic_cast<const TangentJacobians*>(analytic.get());
    ASSERT_NE(tangent, nullptr);
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(X), {m.x(), m.y(), m.z()}},
                           {true, false},
                           tangent),
              1e-12);
  }
}

TEST_P(AnalyticJacobianTest, HybridMotionMatchesAutoDiff) {
  std::mt19937 rng(22);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3d X = testing_util::RandomPose(&rng, GetParam());
    const SE3d H = testing_util::RandomPose(&rng, GetParam());
    const SE3d L_e = testing_util::RandomPose(&rng, GetParam());
    const Eigen::Vector3d m = testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Vector3d z = X.inverse() * (H * (L_e * m)) +
                              testing_util::RandomPoint(&rng, GetParam());
    const Eigen::Matrix3d S = testing_util::RandomSqrtInfo<3>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> analytic(
        HybridMotionFactor::Create(z, S, L_e));
    std::unique_ptr<ceres::CostFunction> autodiff(
        HybridMotionFactor::CreateAutoDiff(z, S, L_e));
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(X),
                            testing_util::PoseArray(H),
                            {m.x(), m.y(), m.z()}},
                           {true, true, false}),
              1e-12);
    const auto* tangent = dynamic_cast<const TangentJacobians*>(analytic.get());
    ASSERT_NE(tangent, nullptr);
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(X),
                            testing_util::PoseArray(H),
                            {m.x(), m.y(), m.z()}},
                           {true, true, false},
                           tangent),
              1e-12);
  }
}

// Random states set the residual xi = Log(E) directly, with rotation angles
// on both sides of the small-angle branch of J_r^{-1} (|phi|^2 = 1e-2) and
// up to 2.5 rad: H_k = H_{k-1} H_{k-2}^{-1} H_{k-1} L_e E L_e^{-1}.
TEST_P(AnalyticJacobianTest, ObjectSmoothingMatchesAutoDiff) {
  std::mt19937 rng(23);
  const double angles[] = {0.0, 0.03, 0.0999, 0.1001, 1.0, 2.5};
  for (int trial = 0; trial < 18; ++trial) {
    const SE3d L_e = testing_util::RandomPose(&rng, GetParam());
    const SE3d H0 = testing_util::RandomPose(&rng, GetParam());
    const SE3d H1 = H0 * SE3d::Exp(testing_util::RandomTangent(
                             &rng, testing_util::Scale(GetParam())));
    Vector6d xi =
        testing_util::RandomTangent(&rng, testing_util::Scale(GetParam()));
    if (GetParam() == StateKind::kRandom) {
      const double angle = angles[trial % 6];
      const Eigen::Vector3d phi = xi.tail<3>();
      xi.tail<3>() = angle * phi.normalized();
    }
    const SE3d H2 =
        H1 * H0.inverse() * H1 * L_e * SE3d::Exp(xi) * L_e.inverse();
    const Matrix6d S = testing_util::RandomSqrtInfo<6>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> analytic(
        ObjectSmoothingFactor::Create(L_e, S));
    std::unique_ptr<ceres::CostFunction> autodiff(
        ObjectSmoothingFactor::CreateAutoDiff(L_e, S));
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(H0),
                            testing_util::PoseArray(H1),
                            testing_util::PoseArray(H2)},
                           {true, true, true}),
              1e-12)
        << "trial " << trial;
    const auto* tangent = dynamic_cast<const TangentJacobians*>(analytic.get());
    ASSERT_NE(tangent, nullptr);
    EXPECT_LT(CompareCosts(*analytic,
                           *autodiff,
                           {testing_util::PoseArray(H0),
                            testing_util::PoseArray(H1),
                            testing_util::PoseArray(H2)},
                           {true, true, true},
                           tangent),
              1e-12)
        << "trial " << trial;
  }
}

TEST_P(AnalyticJacobianTest, OdometryMatchesAutoDiff) {
  std::mt19937 rng(24);
  for (int trial = 0; trial < 12; ++trial) {
    const SE3d X0 = testing_util::RandomPose(&rng, GetParam());
    const SE3d X1 = testing_util::RandomPose(&rng, GetParam());
    // A measured motion near the true one (the usual case) or anywhere.
    const SE3d Z = trial % 2 == 0
                       ? X0.inverse() * X1 *
                             SE3d::Exp(testing_util::RandomTangent(
                                 &rng, testing_util::Scale(GetParam())))
                       : testing_util::RandomPose(&rng, GetParam());
    const Matrix6d S = testing_util::RandomSqrtInfo<6>(&rng, GetParam());
    std::unique_ptr<ceres::CostFunction> analytic(OdometryFactor::Create(Z, S));
    std::unique_ptr<ceres::CostFunction> autodiff(
        OdometryFactor::CreateAutoDiff(Z, S));
    const std::vector<std::vector<double>> blocks = {
        testing_util::PoseArray(X0), testing_util::PoseArray(X1)};
    EXPECT_LT(CompareCosts(*analytic, *autodiff, blocks, {true, true}), 1e-12)
        << "trial " << trial;
    const auto* tangent = dynamic_cast<const TangentJacobians*>(analytic.get());
    ASSERT_NE(tangent, nullptr);
    EXPECT_LT(CompareCosts(*analytic, *autodiff, blocks, {true, true}, tangent),
              1e-12)
        << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(States,
                         AnalyticJacobianTest,
                         ::testing::Values(StateKind::kIdentity,
                                           StateKind::kNearIdentity,
                                           StateKind::kRandom),
                         testing_util::StateKindName);

// The process-wide switch selects the cost type: Create() is the analytic
// SizedCostFunction by default and the autodiff one when switched off.
TEST(JacobianMode, SwitchSelectsAutoDiff) {
  ASSERT_TRUE(UseAnalyticJacobians());
  const Eigen::Vector3d z(1, 2, 3);
  std::unique_ptr<ceres::CostFunction> a(
      StaticPointFactor::Create(z, Eigen::Matrix3d::Identity()));
  SetUseAnalyticJacobians(false);
  std::unique_ptr<ceres::CostFunction> b(
      StaticPointFactor::Create(z, Eigen::Matrix3d::Identity()));
  std::unique_ptr<ceres::CostFunction> c(
      HybridMotionFactor::Create(z, Eigen::Matrix3d::Identity(), SE3d()));
  std::unique_ptr<ceres::CostFunction> d(
      ObjectSmoothingFactor::Create(SE3d(), Matrix6d::Identity()));
  SetUseAnalyticJacobians(true);
  std::unique_ptr<ceres::CostFunction> e(
      ObjectSmoothingFactor::Create(SE3d(), Matrix6d::Identity()));
  using StaticAutoDiff =
      ceres::AutoDiffCostFunction<StaticPointFactor, 3, 7, 3>;
  using HybridAutoDiff =
      ceres::AutoDiffCostFunction<HybridMotionFactor, 3, 7, 7, 3>;
  EXPECT_EQ(dynamic_cast<StaticAutoDiff*>(a.get()), nullptr);
  EXPECT_NE(dynamic_cast<StaticAutoDiff*>(b.get()), nullptr);
  EXPECT_NE(dynamic_cast<HybridAutoDiff*>(c.get()), nullptr);
  using SmoothingAutoDiff =
      ceres::AutoDiffCostFunction<ObjectSmoothingFactor, 6, 7, 7, 7>;
  EXPECT_NE(dynamic_cast<SmoothingAutoDiff*>(d.get()), nullptr);
  EXPECT_EQ(dynamic_cast<SmoothingAutoDiff*>(e.get()), nullptr);
}

}  // namespace
}  // namespace dynojepp
