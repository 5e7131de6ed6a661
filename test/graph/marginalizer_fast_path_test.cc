// The issue-#8 fast paths of the marginaliser against its reference
// implementation (Marginalizer::Options::reference_factorizations: the
// eigendecompositions and autodiff Jacobians of before): the prior factor's
// Jacobians, and the Cholesky priors against the eigen priors on a
// full-rank and on a gauge-free (rank-deficient) pose-and-point problem.
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "../factors/estimation_jacobian_check.h"
#include "Eigen/LU"
#include "dynojepp/factors/pose_prior_factor.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/marginalizer.h"
#include "gtest/gtest.h"
#include "pose_chain.h"

namespace dynojepp {
namespace {

// The prior's Jacobians (fast path) equal the reference path's, for an
// upper-triangular J (Cholesky prior) and a dense one (eigen prior), with
// SE(3) and Euclidean blocks, at and away from x0.
TEST(MarginalPriorFactor, FastJacobiansEqualReference) {
  std::mt19937 rng(5);
  using testing_util::StateKind;
  for (StateKind kind :
       {StateKind::kIdentity, StateKind::kNearIdentity, StateKind::kRandom}) {
    std::vector<MarginalPriorFactor::BlockSpec> specs(3);
    const SE3d x0a = testing_util::RandomPose(&rng, kind);
    const SE3d x0b = testing_util::RandomPose(&rng, kind);
    for (int i : {0, 2}) {
      specs[i].size = 7;
      specs[i].tangent_size = 6;
      specs[i].manifold = SharedSE3Manifold();
      specs[i].x0 = testing_util::PoseArray(i == 0 ? x0a : x0b);
    }
    specs[1].size = 3;
    specs[1].tangent_size = 3;
    specs[1].x0 = {1.0, 2.0, 3.0};
    const SE3d xa = x0a * SE3d::Exp(0.5 * testing_util::RandomTangent(
                                              &rng, testing_util::Scale(kind)));
    const SE3d xb = x0b * SE3d::Exp(0.5 * testing_util::RandomTangent(
                                              &rng, testing_util::Scale(kind)));
    const std::vector<double> pa = testing_util::PoseArray(xa);
    const std::vector<double> pb = testing_util::PoseArray(xb);
    const std::vector<double> pm = {1.5, 2.0, 2.5};
    for (bool triangular : {true, false}) {
      Eigen::MatrixXd J = Eigen::MatrixXd::Random(15, 15);
      if (triangular) J = J.triangularView<Eigen::Upper>().toDenseMatrix();
      const Eigen::VectorXd r0 = Eigen::VectorXd::Random(15);
      const MarginalPriorFactor fast(specs, J, r0);
      const MarginalPriorFactor ref(specs, J, r0, /*reference_jacobians=*/true);
      const double* params[3] = {pa.data(), pm.data(), pb.data()};
      Eigen::VectorXd rf(15), rr(15);
      std::vector<std::vector<double>> jf(3), jr(3);
      double* pjf[3];
      double* pjr[3];
      for (int i = 0; i < 3; ++i) {
        jf[i].assign(15 * specs[i].size, -7.0);  // must be overwritten
        jr[i].assign(15 * specs[i].size, 0.0);
        pjf[i] = jf[i].data();
        pjr[i] = jr[i].data();
      }
      ASSERT_TRUE(fast.Evaluate(params, rf.data(), pjf));
      ASSERT_TRUE(ref.Evaluate(params, rr.data(), pjr));
      EXPECT_LT((rf - rr).norm(), 1e-12 * (1.0 + rr.norm()));
      for (int i = 0; i < 3; ++i) {
        for (size_t k = 0; k < jf[i].size(); ++k) {
          EXPECT_NEAR(jf[i][k], jr[i][k], 1e-10 * (1.0 + std::abs(jr[i][k])))
              << "block " << i << " entry " << k << " triangular "
              << triangular;
        }
      }
      testing_util::ExpectJacobiansMatchNumeric(
          fast, {pa, pm, pb}, {true, false, true});
    }
  }
}

// A pose chain with points seen from three poses each (the points are the
// independent blocks, the poses the dense part). With `anchor` = kFull, a
// prior on x_0 makes every marginal full rank; with kNone the problem has a
// 6-dim gauge freedom and H* is rank-deficient; with kWeakRotation a prior
// with tiny information on x_0's rotation only leaves the 3-dim translation
// gauge and three weak but kept directions.
enum class Anchor { kNone, kFull, kWeakRotation };
void BuildScene(Anchor anchor, Window* w) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  constexpr int kPoses = 6;
  testing_util::AddPoseChain(kPoses, 0.5, &rng, w);
  if (anchor != Anchor::kNone) {
    Matrix6d sqrt_info = 100.0 * Matrix6d::Identity();
    if (anchor == Anchor::kWeakRotation) {
      sqrt_info.setZero();
      sqrt_info.bottomRightCorner<3, 3>() = 3e-3 * Eigen::Matrix3d::Identity();
    }
    w->AddFactor(Module::kEstimation,
                 PosePriorFactor::Create(SE3d(), sqrt_info),
                 nullptr,
                 std::vector<Key>{{'x', 0}});
  }
  for (int j = 0; j < 12; ++j) {
    const Eigen::Vector3d m(0.4 * j + n(rng), 2.0 + n(rng), 0.5 * n(rng));
    w->AddBlock({'l', j}, Module::kEstimation, 0, 3, m.data());
    for (int k = j / 3; k < std::min(kPoses, j / 3 + 3); ++k) {
      const SE3d X = SE3d::FromArray(w->Data({'x', k}));
      const Eigen::Vector3d z =
          X.inverse() * m + 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      w->AddFactor(
          Module::kEstimation,
          StaticPointFactor::Create(z, 50.0 * Eigen::Matrix3d::Identity()),
          nullptr,
          std::vector<Key>{{'x', k}, {'l', j}});
    }
  }
}

// The prior of marginalising x_0, x_1 and the points only they see, fast
// and reference: the same H*, the same J^T J and J^T r0 and the same rank;
// `path` is the fast one's square root (Report::square_root).
void ExpectSamePrior(Anchor anchor, int gauge_dim, const char* path) {
  Window fast_w, ref_w;
  BuildScene(anchor, &fast_w);
  BuildScene(anchor, &ref_w);
  std::vector<Key> marg = {{'x', 0}, {'x', 1}};
  for (int j = 0; j < 3; ++j) marg.push_back({'l', j});
  Marginalizer::Options ref_options;
  ref_options.reference_factorizations = true;
  Marginalizer::Report fr, rr;
  std::string error;
  ASSERT_TRUE(Marginalizer().Marginalize(marg, &fast_w, &fr, &error)) << error;
  ASSERT_TRUE(Marginalizer(ref_options).Marginalize(marg, &ref_w, &rr, &error))
      << error;
  // Kept: x_2 and the points l_3..l_5 that x_1 also sees.
  EXPECT_EQ(rr.kept_dim, 15);
  EXPECT_EQ(rr.prior_rank, rr.kept_dim - gauge_dim);
  EXPECT_EQ(fr.prior_rank, rr.prior_rank);
  EXPECT_EQ(fr.kept_dim, rr.kept_dim);
  EXPECT_EQ(fr.marginalized_dim, rr.marginalized_dim);
  // A certified root, not the eigendecomposition.
  EXPECT_STREQ(fr.square_root, path);
  EXPECT_STREQ(rr.square_root, "eigen");
  const double scale = rr.marginal_hessian.norm();
  EXPECT_LT((fr.marginal_hessian - rr.marginal_hessian).norm(), 1e-12 * scale);
  const auto* pf = dynamic_cast<const MarginalPriorFactor*>(
      fast_w.problem().GetCostFunctionForResidualBlock(fr.prior));
  const auto* pr = dynamic_cast<const MarginalPriorFactor*>(
      ref_w.problem().GetCostFunctionForResidualBlock(rr.prior));
  ASSERT_NE(pf, nullptr);
  ASSERT_NE(pr, nullptr);
  EXPECT_LT((pf->Hessian() - pr->Hessian()).norm(), 1e-10 * scale);
  const Eigen::VectorXd gf = pf->jacobian().transpose() * pf->r0();
  const Eigen::VectorXd gr = pr->jacobian().transpose() * pr->r0();
  EXPECT_LT((gf - gr).norm(), 1e-10 * (1.0 + gr.norm()));
  // The constant of the cost too: |r0|^2 = g*^T H*^+ g*.
  EXPECT_NEAR(pf->r0().squaredNorm(),
              pr->r0().squaredNorm(),
              1e-9 * (1.0 + pr->r0().squaredNorm()));
}

TEST(Marginalizer, CholeskyPriorEqualsEigenPriorWhenFullRank) {
  ExpectSamePrior(Anchor::kFull, /*gauge_dim=*/0, "cholesky");
}

TEST(Marginalizer, RankDeficientPriorFallsBackToEigen) {
  // Without the anchor the 6 gauge directions are not in the prior.
  ExpectSamePrior(Anchor::kNone, /*gauge_dim=*/6, "partitioned");
}

TEST(Marginalizer, PartlyFixedGaugeKeepsTheWeakDirections) {
  // The translation gauge is truncated, the weakly fixed rotation kept.
  ExpectSamePrior(Anchor::kWeakRotation, /*gauge_dim=*/3, "partitioned");
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// The prior's normal equations (how the next marginalisation linearises
// it) equal J_t^T J_t and J_t^T r of its tangent-space Jacobian
// J_t = (ambient Jacobian) * PlusJacobian, away from x0.
TEST(MarginalPriorFactor, NormalEquationsEqualTangentJacobianProducts) {
  std::mt19937 rng(23);
  using testing_util::StateKind;
  for (StateKind kind : {StateKind::kNearIdentity, StateKind::kRandom}) {
    std::vector<MarginalPriorFactor::BlockSpec> specs(3);
    std::vector<std::vector<double>> x(3);
    for (int i : {0, 2}) {
      const SE3d x0 = testing_util::RandomPose(&rng, kind);
      specs[i].size = 7;
      specs[i].tangent_size = 6;
      specs[i].manifold = SharedSE3Manifold();
      specs[i].x0 = testing_util::PoseArray(x0);
      x[i] = testing_util::PoseArray(
          x0 * SE3d::Exp(0.5 * testing_util::RandomTangent(
                                   &rng, testing_util::Scale(kind))));
    }
    specs[1].size = 3;
    specs[1].tangent_size = 3;
    specs[1].x0 = {1.0, 2.0, 3.0};
    x[1] = {1.5, 2.0, 2.5};
    const Eigen::MatrixXd J = Eigen::MatrixXd::Random(15, 15)
                                  .triangularView<Eigen::Upper>()
                                  .toDenseMatrix();
    const Eigen::VectorXd r0 = Eigen::VectorXd::Random(15);
    const MarginalPriorFactor without(specs, J, r0);
    EXPECT_FALSE(without.has_normal_equations());
    const MarginalPriorFactor prior(
        specs, J, r0, false, J.transpose() * J, J.transpose() * r0);
    ASSERT_TRUE(prior.has_normal_equations());
    const double* params[3] = {x[0].data(), x[1].data(), x[2].data()};
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
    ASSERT_TRUE(prior.TangentNormalEquations(params, &H, &g));
    // The reference: Evaluate's Jacobians times each block's PlusJacobian.
    Eigen::VectorXd r(15);
    std::vector<std::vector<double>> jac(3);
    double* pj[3];
    for (int i = 0; i < 3; ++i) {
      jac[i].resize(15 * specs[i].size);
      pj[i] = jac[i].data();
    }
    ASSERT_TRUE(prior.Evaluate(params, r.data(), pj));
    Eigen::MatrixXd Jt(15, 15);
    int col = 0;
    for (int i = 0; i < 3; ++i) {
      using RM = Eigen::
          Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      const Eigen::Map<const RM> ambient(jac[i].data(), 15, specs[i].size);
      if (specs[i].manifold == nullptr) {
        Jt.middleCols(col, 3) = ambient;
      } else {
        RM plus(7, 6);
        specs[i].manifold->PlusJacobian(x[i].data(), plus.data());
        Jt.middleCols(col, 6) = ambient * plus;
      }
      col += specs[i].tangent_size;
    }
    const Eigen::MatrixXd H_ref = Jt.transpose() * Jt;
    const Eigen::VectorXd g_ref = Jt.transpose() * r;
    EXPECT_LT((H - H_ref).norm(), 1e-10 * H_ref.norm());
    EXPECT_LT((g - g_ref).norm(), 1e-10 * (1.0 + g_ref.norm()));
  }
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// internal::TruncatedRoot against its definition on random PSD systems
// [A B; B^T *] = G^T G (A = G^T G of rank r <= n, B = G^T C): J has
// rank(G) rows and J^T J = A, J^T Y = B, J^T y = a; a B with a column
// outside A's range (not a PSD system) is refused.
TEST(TruncatedRoot, SquareRootOfARankDeficientBlock) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto random = [&](int rows, int cols) {
    Eigen::MatrixXd M(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) M(i, j) = n01(rng);
    return M;
  };
  for (const auto& [n, r] :
       std::vector<std::pair<int, int>>{{12, 6}, {40, 34}, {60, 60}, {30, 1}}) {
    // Mixed scales, as priors over poses and points have.
    Eigen::MatrixXd G =
        random(r, n) *
        (random(n, 1).cwiseAbs().array() + 0.1).matrix().asDiagonal();
    // A block without information first and a repeated one: the leading
    // pivots are zero, so the root must pivot.
    G.col(0).setZero();
    if (n > 2) G.col(1) = G.col(2);
    const int rank =
        static_cast<int>(Eigen::FullPivLU<Eigen::MatrixXd>(G).rank());
    const Eigen::MatrixXd A = G.transpose() * G;
    const Eigen::MatrixXd C = random(r, 7);
    const Eigen::MatrixXd B = G.transpose() * C;
    const Eigen::VectorXd a = G.transpose() * random(r, 1);
    Eigen::MatrixXd J, Y, JtJ;
    Eigen::VectorXd y;
    ASSERT_TRUE(internal::TruncatedRoot(A, B, a, 1e-12, &J, &Y, &y, &JtJ))
        << n << " " << r;
    EXPECT_EQ(J.rows(), rank);
    EXPECT_LT((J.transpose() * J - A).norm(), 1e-10 * A.norm());
    EXPECT_LT((JtJ - A).norm(), 1e-10 * A.norm());
    EXPECT_LT((J.transpose() * Y - B).norm(), 1e-10 * A.norm());
    EXPECT_LT((J.transpose() * y - a).norm(), 1e-10 * (a.norm() + A.norm()));
    {
      // A column of B outside A's range.
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
      Eigen::MatrixXd bad = B;
      bad.col(0) += A.norm() * lu.kernel().col(0);
      EXPECT_FALSE(internal::TruncatedRoot(A, bad, a, 1e-12, &J, &Y, &y));
    }
  }
}

}  // namespace
}  // namespace dynojepp
