#include "dynojepp/factors/unicycle_motion_factor.h"

#include <cmath>
#include <memory>
#include <random>

#include "gtest/gtest.h"
#include "planning_factor_test_util.h"

namespace dynojepp {
namespace {

using testing_util::Blocks;
using testing_util::ExpectJacobiansMatchNumeric;
using testing_util::Residuals;

constexpr double kDt = 0.1;

Vector5d Info() { return (Vector5d() << 1.0, 2.0, 3.0, 4.0, 5.0).finished(); }

std::vector<double> PoseArray(const SE3d& T) {
  std::vector<double> p(7);
  T.ToArray(p.data());
  return p;
}

TEST(UnicycleMotionFactorTest, ZeroWhenTheModelHolds) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::unique_ptr<ceres::CostFunction> cost(
      UnicycleMotionFactor::Create(kDt, Info()));
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d x_k(u(rng), u(rng), u(rng));
    const Eigen::Vector2d v_k(u(rng), u(rng));
    const Eigen::Vector2d a_k(u(rng), u(rng));
    const Eigen::Vector2d v_k1 = v_k + a_k * kDt;
    // The next pose from an independent statement of Eq. 8.
    const double th = x_k[2] + v_k1[1] * kDt / 2;
    const std::vector<double> x_k1 = {x_k[0] + v_k1[0] * kDt * std::cos(th),
                                      x_k[1] + v_k1[0] * kDt * std::sin(th),
                                      x_k[2] + v_k1[1] * kDt + 2 * M_PI};
    const Blocks blocks = {{x_k[0], x_k[1], x_k[2]},
                           x_k1,
                           {v_k[0], v_k[1]},
                           {v_k1[0], v_k1[1]},
                           {a_k[0], a_k[1]}};
    EXPECT_LT(Residuals(*cost, blocks).norm(), 1e-12);
  }
}

TEST(UnicycleMotionFactorTest, ResidualIsTheRelativePoseInTheNextFrame) {
  std::unique_ptr<ceres::CostFunction> cost(
      UnicycleMotionFactor::Create(kDt, Vector5d::Ones()));
  // Standing still at the origin; next pose displaced 0.3 along the world y
  // axis with heading pi/2: in its frame, f lies 0.3 behind (-x) it.
  const Blocks blocks = {{0, 0, 0}, {0, 0.3, M_PI / 2}, {0, 0}, {0, 0}, {0, 0}};
  const Eigen::VectorXd r = Residuals(*cost, blocks);
  EXPECT_NEAR(r[0], -0.3, 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], -M_PI / 2, 1e-12);
}

class UnicycleJacobianTest : public ::testing::TestWithParam<int> {};

TEST_P(UnicycleJacobianTest, PlanarAndSE3MatchNumeric) {
  std::mt19937 rng(100 + GetParam());
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Blocks blocks = {{u(rng), u(rng), u(rng)},
                   {u(rng), u(rng), u(rng)},
                   {u(rng), u(rng)},
                   {u(rng), u(rng)},
                   {u(rng), u(rng)}};
  if (GetParam() == 0) {
    // Heading wrap: x_k just below +pi, x_{k+1} just above -pi.
    blocks[0][2] = M_PI - 0.01;
    blocks[1][2] = -M_PI + 0.02;
  } else if (GetParam() == 1) {
    blocks[0][2] = -M_PI + 0.01;
    blocks[1][2] = M_PI - 0.03;
  } else if (GetParam() == 2) {
    // Near the optimum (identity-like state).
    for (auto& b : blocks) {
      for (double& v : b) v = 1e-8 * v;
    }
  }
  std::unique_ptr<ceres::CostFunction> planar(
      UnicycleMotionFactor::Create(kDt, Info()));
  ExpectJacobiansMatchNumeric(*planar, blocks);

  // The analytic cost against its autodiff reference: the same residual and
  // Jacobians to round-off.
  std::unique_ptr<ceres::CostFunction> autodiff(
      UnicycleMotionFactor::CreateAutoDiff(kDt, Info()));
  {
    std::vector<const double*> params;
    for (const auto& b : blocks) params.push_back(b.data());
    double ra[5], rb[5];
    std::vector<std::vector<double>> Ja, Jb;
    std::vector<double*> pa, pb;
    for (const auto& b : blocks) {
      Ja.emplace_back(5 * b.size(), -1.0);
      Jb.emplace_back(5 * b.size(), -2.0);
    }
    for (size_t i = 0; i < blocks.size(); ++i) {
      pa.push_back(Ja[i].data());
      pb.push_back(Jb[i].data());
    }
    ASSERT_TRUE(planar->Evaluate(params.data(), ra, pa.data()));
    ASSERT_TRUE(autodiff->Evaluate(params.data(), rb, pb.data()));
    for (int r = 0; r < 5; ++r) EXPECT_NEAR(ra[r], rb[r], 1e-12) << r;
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (size_t k = 0; k < Ja[i].size(); ++k)
        EXPECT_NEAR(Ja[i][k], Jb[i][k], 1e-12) << "block " << i << " " << k;
    }
  }

  // The SE(3) variant on the same pose (also tilted off the plane a little,
  // which ToPlanar projects away) gives the same residual.
  const SE3d T = FromPlanar(blocks[0][0], blocks[0][1], blocks[0][2]);
  Blocks se3_blocks = blocks;
  se3_blocks[0] = PoseArray(T);
  std::unique_ptr<ceres::CostFunction> se3(
      UnicycleMotionSE3Factor::Create(kDt, Info()));
  EXPECT_LT((Residuals(*se3, se3_blocks) - Residuals(*planar, blocks)).norm(),
            1e-12);
  se3_blocks[0][2] = 0.4;  // z is ignored
  EXPECT_LT((Residuals(*se3, se3_blocks) - Residuals(*planar, blocks)).norm(),
            1e-12);
  ExpectJacobiansMatchNumeric(*se3, se3_blocks);
}

INSTANTIATE_TEST_SUITE_P(States, UnicycleJacobianTest, ::testing::Range(0, 8));

TEST(UnicycleMotionFactorTest, PropagateAgreesWithTheFactor) {
  const Eigen::Vector3d x(1.0, -2.0, 3.0);
  const Eigen::Vector2d v(0.7, -1.3);
  const Eigen::Vector3d x1 = UnicyclePropagate(x, v, kDt);
  std::unique_ptr<ceres::CostFunction> cost(
      UnicycleMotionFactor::Create(kDt, Info()));
  const Blocks blocks = {{x[0], x[1], x[2]},
                         {x1[0], x1[1], x1[2]},
                         {0, 0},
                         {v[0], v[1]},
                         {v[0] / kDt, v[1] / kDt}};
  EXPECT_LT(Residuals(*cost, blocks).norm(), 1e-12);
}

}  // namespace
}  // namespace dynojepp
