// Marginalizer::Options::batched_point_elimination (issue #8): the points
// eliminated in batches of symmetric rank updates give the same prior as
// the per-point elimination before it and as a dense brute-force Schur
// complement of the whole linearised system.
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Eigenvalues"
#include "ceres/loss_function.h"
#include "dynojepp/factors/pose_prior_factor.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/marginalizer.h"
#include "gtest/gtest.h"
#include "pose_chain.h"

namespace dynojepp {
namespace {

constexpr int kPoses = 8;
constexpr int kPoints = 150;  // 450 point columns: three batches

// A pose chain (odometry, a prior on x_0) and kPoints points, point j seen
// from a run of 1..kPoses consecutive poses starting anywhere; every third
// point with a Huber loss, and point 7 seen from one pose through a rank-2
// square-root information (its H_ee is singular: the eigen path).
void BuildScene(Window* w) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, kPoses - 1);
  testing_util::AddPoseChain(kPoses, 0.4, &rng, w);
  w->AddFactor(Module::kEstimation,
               PosePriorFactor::Create(SE3d(), 100.0 * Matrix6d::Identity()),
               nullptr,
               std::vector<Key>{{'x', 0}});
  for (int j = 0; j < kPoints; ++j) {
    const Eigen::Vector3d m(0.1 * j + n(rng), 2.0 + n(rng), 0.5 * n(rng));
    w->AddBlock({'l', j}, Module::kEstimation, 0, 3, m.data());
    int first = pick(rng);
    int last = std::min(kPoses - 1, first + pick(rng));
    if (j == 7) last = first;
    Eigen::Matrix3d sqrt_info = 50.0 * Eigen::Matrix3d::Identity();
    if (j == 7) sqrt_info(2, 2) = 0.0;
    for (int k = first; k <= last; ++k) {
      const SE3d X = SE3d::FromArray(w->Data({'x', k}));
      // Noisy (and for a few points far off) so that the Huber loss acts.
      const double noise = j % 9 == 0 ? 0.5 : 0.01;
      const Eigen::Vector3d z =
          X.inverse() * m + noise * Eigen::Vector3d(n(rng), n(rng), n(rng));
      w->AddFactor(Module::kEstimation,
                   StaticPointFactor::Create(z, sqrt_info),
                   j % 3 == 0 ? new ceres::HuberLoss(1.0) : nullptr,
                   std::vector<Key>{{'x', k}, {'l', j}});
    }
  }
}

std::vector<Key> MargKeys() {
  std::vector<Key> marg = {{'x', 0}, {'x', 1}};
  for (int j = 0; j < kPoints; ++j) marg.push_back({'l', j});
  return marg;
}

// The dense system H = sum J^T J, g = sum J^T r of every factor touching
// `marg`, over [marg, kept] in key order (tangent spaces, loss applied), and
// its Schur complement onto the kept blocks with an eigenvalue-thresholded
// pseudo-inverse of H_MM.
void BruteForcePrior(const Window& w,
                     const std::vector<Key>& marg,
                     Eigen::MatrixXd* Hs,
                     Eigen::VectorXd* gs) {
  std::vector<ceres::ResidualBlockId> blanket;
  for (const Key& key : marg) {
    for (ceres::ResidualBlockId id : w.FactorsOf(key)) blanket.push_back(id);
  }
  w.SortByInsertion(&blanket);
  std::vector<Key> order = marg;
  for (ceres::ResidualBlockId id : blanket) {
    for (const Key& key : w.Factor(id)->keys) {
      if (std::find(order.begin(), order.end(), key) == order.end())
        order.push_back(key);
    }
  }
  std::sort(order.begin() + static_cast<long>(marg.size()), order.end());
  std::vector<int> offset;
  int dim = 0, dim_m = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    offset.push_back(dim);
    dim += w.Find(order[i])->tangent_size;
    if (i + 1 == marg.size()) dim_m = dim;
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  using RM =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  for (ceres::ResidualBlockId id : blanket) {
    const FactorInfo* f = w.Factor(id);
    const int rows =
        w.problem().GetCostFunctionForResidualBlock(id)->num_residuals();
    Eigen::MatrixXd Jf = Eigen::MatrixXd::Zero(rows, dim);
    std::vector<RM> jac(f->keys.size());
    std::vector<double*> ptrs;
    for (size_t b = 0; b < f->keys.size(); ++b) {
      jac[b].resize(rows, w.Find(f->keys[b])->tangent_size);
      ptrs.push_back(jac[b].data());
    }
    Eigen::VectorXd r(rows);
    double cost;
    ASSERT_TRUE(w.problem().EvaluateResidualBlock(
        id, true, &cost, r.data(), ptrs.data()));
    for (size_t b = 0; b < f->keys.size(); ++b) {
      const size_t i = static_cast<size_t>(
          std::find(order.begin(), order.end(), f->keys[b]) - order.begin());
      Jf.middleCols(offset[i], jac[b].cols()) = jac[b];
    }
    H += Jf.transpose() * Jf;
    g += Jf.transpose() * r;
  }
  const Eigen::MatrixXd Hmm = H.topLeftCorner(dim_m, dim_m);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hmm);
  const Eigen::VectorXd& l = es.eigenvalues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(l.size());
  for (int i = 0; i < l.size(); ++i) {
    if (l[i] > 1e-12 * l.maxCoeff()) inv[i] = 1.0 / l[i];
  }
  const Eigen::MatrixXd pinv =
      es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
  const int dim_k = dim - dim_m;
  const auto Hkm = H.bottomLeftCorner(dim_k, dim_m);
  *Hs = H.bottomRightCorner(dim_k, dim_k) - Hkm * pinv * Hkm.transpose();
  *gs = g.tail(dim_k) - Hkm * (pinv * g.head(dim_m));
}

// One marginalisation of the scene; H* from the report, the prior's
// J^T J and J^T r0.
struct Result {
  Marginalizer::Report report;
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr0;
};
Result Marginalise(bool batched) {
  Window w;
  BuildScene(&w);
  Marginalizer::Options options;
  options.batched_point_elimination = batched;
  Result out;
  std::string error;
  EXPECT_TRUE(
      Marginalizer(options).Marginalize(MargKeys(), &w, &out.report, &error))
      << error;
  const auto* prior = dynamic_cast<const MarginalPriorFactor*>(
      w.problem().GetCostFunctionForResidualBlock(out.report.prior));
  EXPECT_NE(prior, nullptr);
  if (prior != nullptr) {
    out.JtJ = prior->jacobian().transpose() * prior->jacobian();
    out.Jtr0 = prior->jacobian().transpose() * prior->r0();
  }
  return out;
}

TEST(BatchedPointElimination, EqualsPerPointElimination) {
  const Result batched = Marginalise(true);
  const Result single = Marginalise(false);
  // Kept: x_2 .. x_7.
  ASSERT_EQ(batched.report.kept_dim, 6 * (kPoses - 2));
  EXPECT_EQ(batched.report.kept_dim, single.report.kept_dim);
  EXPECT_EQ(batched.report.marginalized_dim, single.report.marginalized_dim);
  EXPECT_EQ(batched.report.prior_rank, single.report.prior_rank);
  const double scale = single.report.marginal_hessian.norm();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(
      (batched.report.marginal_hessian - single.report.marginal_hessian).norm(),
      1e-12 * scale);
  EXPECT_LT((batched.JtJ - single.JtJ).norm(), 1e-11 * scale);
  EXPECT_LT((batched.Jtr0 - single.Jtr0).norm(),
            1e-11 * (1.0 + single.Jtr0.norm()));
}

TEST(BatchedPointElimination, EqualsDenseSchurComplement) {
  Window w;
  BuildScene(&w);
  Eigen::MatrixXd Hs;
  Eigen::VectorXd gs;
  BruteForcePrior(w, MargKeys(), &Hs, &gs);
  const Result batched = Marginalise(true);
  ASSERT_EQ(Hs.rows(), batched.report.marginal_hessian.rows());
  const double scale = Hs.norm();
  EXPECT_LT((batched.report.marginal_hessian - Hs).norm(), 1e-9 * scale);
  EXPECT_LT((batched.Jtr0 - gs).norm(), 1e-9 * (1.0 + gs.norm()));
}

}  // namespace
}  // namespace dynojepp
