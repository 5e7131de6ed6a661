#include "dynojepp/graph/marginalizer.h"

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "../factors/estimation_jacobian_check.h"
#include "Eigen/Eigenvalues"
#include "Eigen/LU"
#include "ceres/autodiff_cost_function.h"
#include "ceres/covariance.h"
#include "ceres/solver.h"
#include "dynojepp/factors/odometry_factor.h"
#include "dynojepp/factors/pose_prior_factor.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

// A linear factor r = S (sum_i A_i x_i - z) over 2D blocks.
struct Linear2 {
  std::vector<Mat2> A;
  Vec2 z;
  Mat2 S;
};

class LinearCost : public ceres::CostFunction {
 public:
  explicit LinearCost(Linear2 f) : f_(std::move(f)) {
    set_num_residuals(2);
    for (size_t i = 0; i < f_.A.size(); ++i) {
      mutable_parameter_block_sizes()->push_back(2);
    }
  }
  bool Evaluate(double const* const* x,
                double* residuals,
                double** jacobians) const override {
    Vec2 e = -f_.z;
    for (size_t i = 0; i < f_.A.size(); ++i) {
      e += f_.A[i] * Eigen::Map<const Vec2>(x[i]);
    }
    Eigen::Map<Vec2> r(residuals);
    r = f_.S * e;
    if (jacobians) {
      for (size_t i = 0; i < f_.A.size(); ++i) {
        if (jacobians[i] == nullptr) continue;
        Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> J(
            jacobians[i]);
        J = f_.S * f_.A[i];
      }
    }
    return true;
  }

 private:
  Linear2 f_;
};

Mat2 RandomMat(std::mt19937* rng, double diag) {
  std::normal_distribution<double> n(0.0, 0.3);
  Mat2 m;
  m << diag + n(*rng), n(*rng), n(*rng), diag + n(*rng);
  return m;
}

Vec2 RandomVec(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec2(n(*rng), n(*rng));
}

// A linear-Gaussian SLAM chain: poses x_k (2D), a prior on x_0, odometry
// x_k - x_{k-1}, absolute measurements every third frame, and landmarks l_j
// each seen by four consecutive frames (l_j - x_k).
struct ChainFactor {
  Linear2 f;
  std::vector<Key> keys;
  int64_t frame;
};

std::vector<ChainFactor> MakeChain(int frames, std::mt19937* rng) {
  std::vector<ChainFactor> out;
  auto add = [&](std::vector<Key> keys, std::vector<Mat2> A, int64_t frame) {
    ChainFactor c;
    c.f.A = std::move(A);
    c.f.z = RandomVec(rng);
    c.f.S = RandomMat(rng, 2.0).triangularView<Eigen::Upper>();
    c.keys = std::move(keys);
    c.frame = frame;
    out.push_back(std::move(c));
  };
  add({{'x', 0}}, {RandomMat(rng, 1.0)}, 0);
  for (int k = 1; k < frames; ++k) {
    add({{'x', k - 1}, {'x', k}}, {-Mat2::Identity(), RandomMat(rng, 1.0)}, k);
    if (k % 3 == 0) add({{'x', k}}, {RandomMat(rng, 1.0)}, k);
    // Landmark j = k / 2 is seen by frames 2j .. 2j + 3.
    for (int j = std::max(0, (k - 3 + 1) / 2); 2 * j <= k; ++j) {
      add({{'x', k}, {'l', j}}, {-Mat2::Identity(), RandomMat(rng, 1.0)}, k);
    }
  }
  return out;
}

void SolveTight(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  // Converged when the gradient is at round-off level (the Hessians here have
  // eigenvalues of order one, so the estimate is within ~1e-12).
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-13;
  options.parameter_tolerance = 1e-16;
  options.initial_trust_region_radius = 1e12;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  ASSERT_LT(summary.iterations.back().gradient_max_norm, 1e-9);
}

Mat2 Covariance2(ceres::Problem* problem, const double* block) {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs = {{block, block}};
  EXPECT_TRUE(covariance.Compute(pairs, problem));
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> c;
  covariance.GetCovarianceBlock(block, block, c.data());
  return c;
}

class LinearChainTest : public ::testing::TestWithParam<int> {};

// Fixed-lag smoothing with marginalisation equals the batch solution of the
// in-window variables (means and marginal covariances) on a linear-Gaussian
// problem, whatever the linearisation points.
TEST_P(LinearChainTest, FixedLagEqualsBatch) {
  const int lag = GetParam();
  constexpr int kFrames = 30;
  std::mt19937 rng(7);
  const std::vector<ChainFactor> chain = MakeChain(kFrames, &rng);

  Window window;
  Marginalizer marginalizer;
  std::map<Key, int64_t> last_seen;  // last frame whose factors touch a key
  for (const ChainFactor& c : chain) {
    for (const Key& key : c.keys) last_seen[key] = c.frame;
  }
  std::normal_distribution<double> noise(0.0, 5.0);
  int64_t oldest = 0;
  int marginalizations = 0;
  for (int k = 0; k < kFrames; ++k) {
    for (const ChainFactor& c : chain) {
      if (c.frame != k) continue;
      for (const Key& key : c.keys) {
        if (!window.Has(key)) {
          // Deliberately poor initial values: the prior must not care.
          const Vec2 init = 10.0 * RandomVec(&rng);
          window.AddBlock(key, Module::kEstimation, k, 2, init.data());
        }
      }
      ASSERT_NE(
          window.AddFactor(
              Module::kEstimation, new LinearCost(c.f), nullptr, c.keys, k),
          nullptr);
    }
    SolveTight(&window.problem());
    if (k - oldest + 1 > lag) {
      // Marginalise the oldest pose and every landmark not seen after it.
      std::vector<Key> marg = {{'x', oldest}};
      for (const Key& key : window.Keys()) {
        if (key.symbol == 'l' && last_seen[key] <= oldest) marg.push_back(key);
      }
      // Perturb the linearisation point: the linear prior is exact anyway
      // (and away from the optimum g_M != 0, so every term of the Schur
      // complement matters).
      for (const Key& key : window.Keys()) {
        double* d = window.Data(key);
        d[0] += noise(rng);
        d[1] += noise(rng);
      }
      Marginalizer::Report report;
      std::string error;
      ASSERT_TRUE(marginalizer.Marginalize(marg, &window, &report, &error))
          << error;
      EXPECT_GT(report.prior_rank, 0);
      ++marginalizations;
      ++oldest;
      SolveTight(&window.problem());
    }
  }
  EXPECT_EQ(marginalizations, kFrames - lag);

  // Batch over everything.
  Window batch;
  for (const ChainFactor& c : chain) {
    for (const Key& key : c.keys) {
      if (!batch.Has(key)) {
        const Vec2 zero = Vec2::Zero();
        batch.AddBlock(key, Module::kEstimation, c.frame, 2, zero.data());
      }
    }
    batch.AddFactor(Module::kEstimation, new LinearCost(c.f), nullptr, c.keys);
  }
  SolveTight(&batch.problem());

  int compared = 0;
  for (const Key& key : window.Keys()) {
    const Vec2 a = Eigen::Map<const Vec2>(window.Data(key));
    const Vec2 b = Eigen::Map<const Vec2>(batch.Data(key));
    EXPECT_LT((a - b).norm(), 1e-9) << KeyToString(key);
    const Mat2 ca = Covariance2(&window.problem(), window.Data(key));
    const Mat2 cb = Covariance2(&batch.problem(), batch.Data(key));
    EXPECT_LT((ca - cb).norm(), 1e-9) << KeyToString(key) << "\n"
                                      << ca << "\n"
                                      << cb;
    ++compared;
  }
  EXPECT_GE(compared, lag);
}

INSTANTIATE_TEST_SUITE_P(Lags, LinearChainTest, ::testing::Values(1, 3, 8));

// Directed factors and factors owned by other modules never enter the prior.
TEST(Marginalizer, OnlyUndirectedEstimationFactorsEnterThePrior) {
  std::mt19937 rng(3);
  auto build = [&](Window* w, bool with_others) {
    std::mt19937 r(5);
    const Vec2 zero = Vec2::Zero();
    for (int k = 0; k < 3; ++k)
      w->AddBlock({'x', k}, Module::kEstimation, k, 2, zero.data());
    w->AddBlock({'u', 0}, Module::kPlanning, 0, 2, zero.data());
    Linear2 prior{{Mat2::Identity()}, RandomVec(&r), Mat2::Identity()};
    w->AddFactor(Module::kEstimation,
                 new LinearCost(prior),
                 nullptr,
                 std::vector<Key>{{'x', 0}});
    for (int k = 1; k < 3; ++k) {
      Linear2 odo{{-Mat2::Identity(), Mat2::Identity()},
                  RandomVec(&r),
                  RandomMat(&r, 1.0)};
      w->AddFactor(Module::kEstimation,
                   new LinearCost(odo),
                   nullptr,
                   std::vector<Key>{{'x', k - 1}, {'x', k}});
    }
    if (with_others) {
      // Planning factor between x_0 and x_1 (not directed) and a directed
      // estimation-owned one: both must be ignored.
      Linear2 p{{Mat2::Identity(), Mat2::Identity()},
                RandomVec(&rng),
                3 * Mat2::Identity()};
      w->AddFactor(Module::kPlanning,
                   new LinearCost(p),
                   nullptr,
                   std::vector<Key>{{'x', 0}, {'x', 1}});
      w->AddFactor(Module::kEstimation,
                   MakeDirected(new LinearCost(p), {0}),
                   nullptr,
                   std::vector<Key>{{'x', 0}, {'u', 0}});
    }
  };
  Window plain, mixed;
  build(&plain, false);
  build(&mixed, true);
  Marginalizer m;
  Marginalizer::Report rp, rm;
  std::string error;
  ASSERT_TRUE(m.Marginalize({{'x', 0}}, &plain, &rp, &error));
  ASSERT_TRUE(m.Marginalize({{'x', 0}}, &mixed, &rm, &error));
  EXPECT_EQ(rm.num_dropped_factors, 2);
  EXPECT_EQ(rp.num_dropped_factors, 0);
  EXPECT_EQ(rm.kept_dim, rp.kept_dim);  // u_0 is not in the prior
  EXPECT_LT((rm.marginal_hessian - rp.marginal_hessian).norm(), 1e-12);
  EXPECT_FALSE(mixed.Has({'x', 0}));
  EXPECT_TRUE(mixed.Has({'u', 0}));
  // Only the prior and the x1-x2 odometry remain (the planning factors went
  // with x_0).
  EXPECT_EQ(mixed.NumFactors(), 2);
}

TEST(Marginalizer, UnknownKeyLeavesTheWindowUnchanged) {
  Window w;
  const Vec2 zero = Vec2::Zero();
  w.AddBlock({'x', 0}, Module::kEstimation, 0, 2, zero.data());
  std::string error;
  EXPECT_FALSE(
      Marginalizer().Marginalize({{'x', 0}, {'x', 7}}, &w, nullptr, &error));
  EXPECT_NE(error.find("x(7,0)"), std::string::npos) << error;
  EXPECT_TRUE(w.Has({'x', 0}));
}

// The SE(3) prior's Jacobians are exact away from the linearisation point.
TEST(MarginalPriorFactor, JacobiansMatchNumericAwayFromX0) {
  std::mt19937 rng(9);
  using testing_util::StateKind;
  for (StateKind kind :
       {StateKind::kIdentity, StateKind::kNearIdentity, StateKind::kRandom}) {
    std::vector<MarginalPriorFactor::BlockSpec> specs(2);
    const SE3d x0 = testing_util::RandomPose(&rng, kind);
    specs[0].size = 7;
    specs[0].tangent_size = 6;
    specs[0].manifold = SharedSE3Manifold();
    specs[0].x0 = testing_util::PoseArray(x0);
    specs[1].size = 3;
    specs[1].tangent_size = 3;
    specs[1].x0 = {1.0, 2.0, 3.0};
    Eigen::MatrixXd J = Eigen::MatrixXd::Random(9, 9);
    Eigen::VectorXd r0 = Eigen::VectorXd::Random(9);
    MarginalPriorFactor prior(specs, J, r0);
    const SE3d x = x0 * SE3d::Exp(0.5 * testing_util::RandomTangent(
                                            &rng, testing_util::Scale(kind)));
    testing_util::ExpectJacobiansMatchNumeric(
        prior, {testing_util::PoseArray(x), {1.5, 2.0, 2.5}}, {true, false});
  }
}

// The tangent-space Jacobians (TangentJacobians, what SchurLm takes) are the
// ambient ones times each block's PlusJacobian, as Ceres forms them, in the
// fast and the reference mode and with a dense or an upper-triangular J;
// the residuals are the same.
TEST(MarginalPriorFactor, TangentJacobiansAreAmbientTimesPlusJacobian) {
  std::mt19937 rng(13);
  using testing_util::StateKind;
  for (const bool reference : {false, true}) {
    for (const bool triangular : {false, true}) {
      std::vector<MarginalPriorFactor::BlockSpec> specs(3);
      const SE3d x0 = testing_util::RandomPose(&rng, StateKind::kRandom);
      const SE3d y0 = testing_util::RandomPose(&rng, StateKind::kRandom);
      for (int b : {0, 2}) {
        specs[b].size = 7;
        specs[b].tangent_size = 6;
        specs[b].manifold = SharedSE3Manifold();
      }
      specs[0].x0 = testing_util::PoseArray(x0);
      specs[2].x0 = testing_util::PoseArray(y0);
      specs[1].size = 3;
      specs[1].tangent_size = 3;
      specs[1].x0 = {1.0, 2.0, 3.0};
      Eigen::MatrixXd J = Eigen::MatrixXd::Random(16, 15);
      if (triangular) J.triangularView<Eigen::StrictlyLower>().setZero();
      const Eigen::VectorXd r0 = Eigen::VectorXd::Random(16);
      const MarginalPriorFactor prior(specs, J, r0, reference);
      const auto x = testing_util::PoseArray(
          x0 * SE3d::Exp(0.5 * testing_util::RandomTangent(&rng, 1.0)));
      const auto y = testing_util::PoseArray(
          y0 * SE3d::Exp(0.5 * testing_util::RandomTangent(&rng, 1.0)));
      const std::vector<double> p = {1.5, 2.0, 2.5};
      const double* params[3] = {x.data(), p.data(), y.data()};
      using RowMat = Eigen::Matrix<double, -1, -1, Eigen::RowMajor>;
      std::vector<RowMat> ambient = {
          RowMat(16, 7), RowMat(16, 3), RowMat(16, 7)};
      std::vector<RowMat> tangent = {
          RowMat(16, 6), RowMat(16, 3), RowMat(16, 6)};
      double* ap[3] = {ambient[0].data(), ambient[1].data(), ambient[2].data()};
      double* tp[3] = {tangent[0].data(), tangent[1].data(), tangent[2].data()};
      Eigen::VectorXd ra(16), rt(16);
      ASSERT_TRUE(prior.Evaluate(params, ra.data(), ap));
      ASSERT_TRUE(prior.EvaluateTangent(params, rt.data(), tp));
      EXPECT_LT((rt - ra).norm(), 1e-14 * ra.norm());
      for (int b = 0; b < 3; ++b) {
        EXPECT_EQ(prior.TangentSize(b), specs[b].tangent_size);
        RowMat expected = ambient[b];
        if (specs[b].manifold != nullptr) {
          RowMat plus(7, 6);
          ASSERT_TRUE(specs[b].manifold->PlusJacobian(params[b], plus.data()));
          expected = ambient[b] * plus;
        }
        EXPECT_LT((tangent[b] - expected).norm(), 1e-12 * expected.norm())
            << "reference " << reference << " triangular " << triangular
            << " block " << b;
      }
    }
  }
}

// The SE(3) marginal prior stays symmetric positive semi-definite over 1000
// marginalisations of a pose chain with loop-free odometry and absolute fixes.
TEST(Marginalizer, PriorStaysPositiveSemiDefiniteOver1000Marginalizations) {
  std::mt19937 rng(21);
  Window w;
  Marginalizer::Options mo;
  mo.report_eigenvalues = true;  // the range is checked below
  Marginalizer m(mo);
  const Matrix6d S = 10.0 * Matrix6d::Identity();
  SE3d truth;
  auto add_pose = [&](int k, const SE3d& init) {
    double a[7];
    init.ToArray(a);
    w.AddBlock({'x', k}, Module::kEstimation, k, 7, a, SharedSE3Manifold());
  };
  add_pose(0, truth);
  w.AddFactor(Module::kEstimation,
              PosePriorFactor::Create(truth, 100.0 * Matrix6d::Identity()),
              nullptr,
              std::vector<Key>{{'x', 0}});
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 10;
  options.logging_type = ceres::SILENT;
  constexpr int kLag = 4;
  double worst_negative = 0.0;
  for (int k = 1; k <= 1000 + kLag; ++k) {
    Vector6d v;
    v << 0.3, 0.0, 0.0, 0.01, 0.02, 0.1;
    const SE3d step = SE3d::Exp(v);
    const SE3d Z =
        step * SE3d::Exp(0.01 * testing_util::RandomTangent(&rng, 1.0));
    const SE3d prev = SE3d::FromArray(w.Data({'x', k - 1}));
    add_pose(k, prev * Z);
    w.AddFactor(Module::kEstimation,
                OdometryFactor::Create(Z, S),
                nullptr,
                std::vector<Key>{{'x', k - 1}, {'x', k}});
    ceres::Solver::Summary summary;
    ceres::Solve(options, &w.problem(), &summary);
    if (k >= kLag) {
      Marginalizer::Report report;
      std::string error;
      ASSERT_TRUE(m.Marginalize({{'x', k - kLag}}, &w, &report, &error))
          << error;
      const Eigen::MatrixXd& H = report.marginal_hessian;
      ASSERT_EQ(H.rows(), 6);
      EXPECT_EQ((H - H.transpose()).norm(), 0.0);
      worst_negative = std::min(worst_negative,
                                report.min_eigenvalue / report.max_eigenvalue);
      EXPECT_GE(report.min_eigenvalue, -1e-9 * report.max_eigenvalue)
          << "marginalisation " << k;
      EXPECT_EQ(report.prior_rank, 6);
      const auto* prior = dynamic_cast<const MarginalPriorFactor*>(
          w.problem().GetCostFunctionForResidualBlock(report.prior));
      ASSERT_NE(prior, nullptr);
      const Eigen::MatrixXd Hp = prior->Hessian();
      EXPECT_LT((Hp - H).norm(), 1e-9 * H.norm());
    }
  }
  EXPECT_EQ(w.NumBlocks(), kLag);
  EXPECT_GE(worst_negative, -1e-12);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// Dense H = sum J^T J and g = sum J^T r of linear 2D factors over `order`.
void Accumulate(const std::vector<std::pair<Linear2, std::vector<int>>>& fs,
                const std::vector<Vec2>& x,
                Eigen::MatrixXd* H,
                Eigen::VectorXd* g) {
  const int n = static_cast<int>(x.size());
  *H = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  *g = Eigen::VectorXd::Zero(2 * n);
  for (const auto& [f, idx] : fs) {
    Vec2 e = -f.z;
    for (size_t i = 0; i < idx.size(); ++i) e += f.A[i] * x[idx[i]];
    const Vec2 r = f.S * e;
    for (size_t a = 0; a < idx.size(); ++a) {
      const Mat2 Ja = f.S * f.A[a];
      g->segment<2>(2 * idx[a]) += Ja.transpose() * r;
      for (size_t b = 0; b < idx.size(); ++b)
        H->block<2, 2>(2 * idx[a], 2 * idx[b]) +=
            Ja.transpose() * (f.S * f.A[b]);
    }
  }
}

// Schur complement of the first `m` dimensions.
void Schur(const Eigen::MatrixXd& H,
           const Eigen::VectorXd& g,
           int m,
           Eigen::MatrixXd* Hs,
           Eigen::VectorXd* gs) {
  const int k = static_cast<int>(H.rows()) - m;
  const Eigen::MatrixXd Hmm_inv = H.topLeftCorner(m, m).inverse();
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(k, m);
  *Hs = H.bottomRightCorner(k, k) - Hkm * Hmm_inv * Hkm.transpose();
  *gs = g.tail(k) - Hkm * Hmm_inv * g.head(m);
}

// Ego blocks x (marginalised), y (kept); object blocks a (marginalised), b
// (kept). Ego factors: prior on x, odometry x-y, prior on y; object factors:
// a measurement over (x, a) and a link (a, b).
struct GroupScene {
  std::vector<Vec2> x;  // x, y, a, b
  Linear2 prior_x, odo, prior_y, obs, link;
};

GroupScene MakeGroupScene() {
  std::mt19937 rng(21);
  GroupScene s;
  for (int i = 0; i < 4; ++i) s.x.push_back(RandomVec(&rng));
  s.prior_x = {{Mat2::Identity()}, RandomVec(&rng), RandomMat(&rng, 2.0)};
  s.odo = {{-Mat2::Identity(), Mat2::Identity()},
           RandomVec(&rng),
           RandomMat(&rng, 3.0)};
  s.prior_y = {{Mat2::Identity()}, RandomVec(&rng), RandomMat(&rng, 1.0)};
  s.obs = {{RandomMat(&rng, 1.0), RandomMat(&rng, 1.0)},
           RandomVec(&rng),
           RandomMat(&rng, 2.0)};
  s.link = {{-Mat2::Identity(), Mat2::Identity()},
            RandomVec(&rng),
            RandomMat(&rng, 1.5)};
  return s;
}

const Key kX{'x', 0}, kY{'x', 1}, kA{'m', 0}, kB{'m', 1};

// Builds the window; ids: prior_x, odo, prior_y, obs, link.
std::vector<ceres::ResidualBlockId> BuildGroupWindow(const GroupScene& s,
                                                     Window* w) {
  const Key keys[4] = {kX, kY, kA, kB};
  for (int i = 0; i < 4; ++i)
    w->AddBlock(keys[i], Module::kEstimation, 0, 2, s.x[i].data());
  std::vector<ceres::ResidualBlockId> ids;
  ids.push_back(w->AddFactor(Module::kEstimation,
                             new LinearCost(s.prior_x),
                             nullptr,
                             std::vector<Key>{kX}));
  ids.push_back(w->AddFactor(Module::kEstimation,
                             new LinearCost(s.odo),
                             nullptr,
                             std::vector<Key>{kX, kY}));
  ids.push_back(w->AddFactor(Module::kEstimation,
                             new LinearCost(s.prior_y),
                             nullptr,
                             std::vector<Key>{kY}));
  ids.push_back(w->AddFactor(Module::kEstimation,
                             new LinearCost(s.obs),
                             nullptr,
                             std::vector<Key>{kX, kA}));
  ids.push_back(w->AddFactor(Module::kEstimation,
                             new LinearCost(s.link),
                             nullptr,
                             std::vector<Key>{kA, kB}));
  return ids;
}

const MarginalPriorFactor* PriorOf(const Window& w, ceres::ResidualBlockId id) {
  return dynamic_cast<const MarginalPriorFactor*>(
      w.problem().GetCostFunctionForResidualBlock(id));
}

// One group with everything is the exact marginalisation.
TEST(MarginalizeGroups, OneGroupEqualsMarginalize) {
  const GroupScene s = MakeGroupScene();
  Window exact, grouped;
  BuildGroupWindow(s, &exact);
  const std::vector<ceres::ResidualBlockId> ids = BuildGroupWindow(s, &grouped);
  Marginalizer m;
  Marginalizer::Report report;
  std::string error;
  ASSERT_TRUE(m.Marginalize({kX, kA}, &exact, &report, &error)) << error;
  Marginalizer::Group all;
  all.keys = {kX, kA};
  all.factors = {ids[0], ids[1], ids[3], ids[4]};
  std::vector<Marginalizer::Report> reports;
  ASSERT_TRUE(m.MarginalizeGroups({all}, &grouped, &reports, &error)) << error;
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_LT((reports[0].marginal_hessian - report.marginal_hessian).norm(),
            1e-12);
  const MarginalPriorFactor* pe = PriorOf(exact, report.prior);
  const MarginalPriorFactor* pg = PriorOf(grouped, reports[0].prior);
  ASSERT_NE(pe, nullptr);
  ASSERT_NE(pg, nullptr);
  EXPECT_LT((pe->jacobian().transpose() * pe->r0() -
             pg->jacobian().transpose() * pg->r0())
                .norm(),
            1e-12);
  EXPECT_EQ(exact.NumFactors(), grouped.NumFactors());
}

// Two groups: the ego prior is the exact marginal of the ego factors over
// y; the object prior is the marginal over a of the object factors with x
// replaced by A y (linear substitution), over (y, b). References by hand.
TEST(MarginalizeGroups, SubstitutionConditionsTheSharedBlock) {
  const GroupScene s = MakeGroupScene();
  Window w;
  const std::vector<ceres::ResidualBlockId> ids = BuildGroupWindow(s, &w);
  std::mt19937 rng(4);
  const Mat2 A = RandomMat(&rng, 1.0);
  Marginalizer::Group ego, object;
  ego.keys = {kX};
  ego.factors = {ids[0], ids[1]};
  object.keys = {kA};
  object.factors = {ids[3], ids[4]};
  object.substitutions.push_back({kX, kY, A});
  std::vector<Marginalizer::Report> reports;
  std::string error;
  ASSERT_TRUE(
      Marginalizer().MarginalizeGroups({ego, object}, &w, &reports, &error))
      << error;
  ASSERT_EQ(reports.size(), 2u);

  // Ego: blocks (x, y) -> over y.
  Eigen::MatrixXd H, Hs;
  Eigen::VectorXd g, gs;
  Accumulate({{s.prior_x, {0}}, {s.odo, {0, 1}}}, {s.x[0], s.x[1]}, &H, &g);
  Schur(H, g, 2, &Hs, &gs);
  const MarginalPriorFactor* pe = PriorOf(w, reports[0].prior);
  ASSERT_NE(pe, nullptr);
  EXPECT_LT((pe->Hessian() - Hs).norm(), 1e-9 * Hs.norm());
  EXPECT_LT((pe->jacobian().transpose() * pe->r0() - gs).norm(), 1e-9);

  // Object: the measurement's x columns times A go to y; blocks (a, y, b).
  Linear2 obs_y = s.obs;  // r = S (A_x x + A_a a - z), x -> x0 + A (y - y0)
  const Vec2 shift = s.obs.A[0] * (s.x[0] - A * s.x[1]);
  obs_y.A = {s.obs.A[1], s.obs.A[0] * A};
  obs_y.z = s.obs.z - shift;
  // (The prior's blocks are in key order: b = m(1) before y = x(1).)
  Accumulate(
      {{obs_y, {0, 2}}, {s.link, {0, 1}}}, {s.x[2], s.x[3], s.x[1]}, &H, &g);
  Schur(H, g, 2, &Hs, &gs);
  const MarginalPriorFactor* po = PriorOf(w, reports[1].prior);
  ASSERT_NE(po, nullptr);
  ASSERT_EQ(w.Factor(reports[1].prior)->keys, (std::vector<Key>{kB, kY}));
  EXPECT_LT((po->Hessian() - Hs).norm(), 1e-9 * Hs.norm());
  EXPECT_LT((po->jacobian().transpose() * po->r0() - gs).norm(), 1e-9);
  EXPECT_FALSE(w.Has(kX));
  EXPECT_FALSE(w.Has(kA));
  // The two priors and the prior on y.
  EXPECT_EQ(w.NumFactors(), 3);
}

TEST(MarginalizeGroups, AFactorInNoGroupLeavesTheWindowUnchanged) {
  const GroupScene s = MakeGroupScene();
  Window w;
  const std::vector<ceres::ResidualBlockId> ids = BuildGroupWindow(s, &w);
  Marginalizer::Group ego;
  ego.keys = {kX, kA};
  ego.factors = {ids[0], ids[1], ids[3]};  // the link (a, b) is missing
  std::string error;
  EXPECT_FALSE(Marginalizer().MarginalizeGroups({ego}, &w, nullptr, &error));
  EXPECT_NE(error.find("no group"), std::string::npos) << error;
  EXPECT_TRUE(w.Has(kX));
  EXPECT_TRUE(w.Has(kA));
  EXPECT_EQ(w.NumFactors(), 5);
  // A group factor touching another group's block without a substitution.
  Marginalizer::Group e2, o2;
  e2.keys = {kX};
  e2.factors = {ids[0], ids[1]};
  o2.keys = {kA};
  o2.factors = {ids[3], ids[4]};
  EXPECT_FALSE(Marginalizer().MarginalizeGroups({e2, o2}, &w, nullptr, &error));
  EXPECT_NE(error.find("another group"), std::string::npos) << error;
  EXPECT_EQ(w.NumFactors(), 5);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// A factor shared between two groups that both eliminate x: the sum of the
// two priors is never more informative than the exact prior (the Schur
// complement is concave), and it is exact when one group gets everything.
TEST(MarginalizeGroups, SharedFactorGivesAConservativePrior) {
  const GroupScene s = MakeGroupScene();
  Window exact, split;
  BuildGroupWindow(s, &exact);
  const std::vector<ceres::ResidualBlockId> ids = BuildGroupWindow(s, &split);
  std::string error;
  Marginalizer::Report report;
  ASSERT_TRUE(Marginalizer().Marginalize({kX, kA}, &exact, &report, &error));
  Marginalizer::Group ego, object;
  ego.keys = {kX};
  ego.factors = {ids[0]};
  ego.shared = {{ids[1], 0.5}};
  object.keys = {kX, kA};
  object.factors = {ids[3], ids[4]};
  object.shared = {{ids[1], 0.5}};
  std::vector<Marginalizer::Report> reports;
  ASSERT_TRUE(
      Marginalizer().MarginalizeGroups({ego, object}, &split, &reports, &error))
      << error;
  ASSERT_EQ(reports.size(), 2u);
  // Both priors over (b, y) in key order: ego over y only.
  ASSERT_EQ(split.Factor(reports[0].prior)->keys, (std::vector<Key>{kY}));
  ASSERT_EQ(split.Factor(reports[1].prior)->keys, (std::vector<Key>{kB, kY}));
  Eigen::MatrixXd sum = PriorOf(split, reports[1].prior)->Hessian();
  sum.bottomRightCorner<2, 2>() += PriorOf(split, reports[0].prior)->Hessian();
  const Eigen::MatrixXd excess = report.marginal_hessian - sum;
  const double min_eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(excess).eigenvalues()(0);
  EXPECT_GT(min_eig, -1e-9 * report.marginal_hessian.norm());
  // It does lose something here (x is coupled to both y and a).
  EXPECT_GT(excess.norm(), 1e-6);
  // The ego prior is the marginal of its factors with the shared one's
  // information halved (residual and Jacobian scaled by sqrt(0.5)).
  Linear2 half_odo = s.odo;
  half_odo.S *= std::sqrt(0.5);
  Eigen::MatrixXd H, Hs;
  Eigen::VectorXd g, gs;
  Accumulate({{s.prior_x, {0}}, {half_odo, {0, 1}}}, {s.x[0], s.x[1]}, &H, &g);
  Schur(H, g, 2, &Hs, &gs);
  const MarginalPriorFactor* pe = PriorOf(split, reports[0].prior);
  EXPECT_LT((pe->Hessian() - Hs).norm(), 1e-9 * Hs.norm());
  EXPECT_LT((pe->jacobian().transpose() * pe->r0() - gs).norm(), 1e-9);
  // Weights that do not sum to 1 are refused.
  Window w;
  const std::vector<ceres::ResidualBlockId> ids2 = BuildGroupWindow(s, &w);
  ego.factors = {ids2[0]};
  ego.shared = {{ids2[1], 0.5}};
  object.factors = {ids2[3], ids2[4]};
  object.shared = {{ids2[1], 0.25}};
  EXPECT_FALSE(
      Marginalizer().MarginalizeGroups({ego, object}, &w, nullptr, &error));
  EXPECT_EQ(w.NumFactors(), 5);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// Three object groups that each eliminate their own h(g, 0) from factors
// over it, their h(g, 1) and the ego blocks x1..x3 (kept by all three).
// Group 2's h(2, 1) has a zero Jacobian in its only factor. With
// `ego_only_groups`, groups 3 and 4 eliminate h(g, 0) from factors over it
// and x1, x2 (x1, x3) alone: their priors have no block of their own.
struct MergeScene {
  std::map<Key, Vec2> x;
  std::vector<std::pair<Linear2, std::vector<Key>>> factors;
};

// ego_only_groups: two more groups whose priors are over x alone.
// shared_factors: per object group that many more factors over h(g, 0) and
// all of x1..x3, so that a group's part over x alone has full rank.
MergeScene MakeMergeScene(bool ego_only_groups = false,
                          int shared_factors = 0) {
  std::mt19937 rng(21);
  MergeScene s;
  const Key x1{'x', 1}, x2{'x', 2}, x3{'x', 3};
  for (const Key& k : {x1, x2, x3}) s.x[k] = RandomVec(&rng);
  auto add = [&](std::vector<Key> keys, std::vector<Mat2> A) {
    Linear2 f{std::move(A), RandomVec(&rng), RandomMat(&rng, 2.0)};
    s.factors.push_back({f, std::move(keys)});
  };
  add({x1, x2}, {-Mat2::Identity(), RandomMat(&rng, 1.0)});
  add({x2, x3}, {-Mat2::Identity(), RandomMat(&rng, 1.0)});
  for (int64_t g = 0; g < 3; ++g) {
    const Key h0{'h', g, 0}, h1{'h', g, 1};
    s.x[h0] = RandomVec(&rng);
    s.x[h1] = RandomVec(&rng);
    const Mat2 A1 = g == 2 ? Mat2::Zero() : RandomMat(&rng, 1.0);
    add({h0, x1}, {RandomMat(&rng, 1.0), RandomMat(&rng, 1.0)});
    add({h0, h1, x2}, {RandomMat(&rng, 1.0), A1, RandomMat(&rng, 1.0)});
    add({h0, x3}, {RandomMat(&rng, 1.0), RandomMat(&rng, 1.0)});
    for (int k = 0; k < shared_factors; ++k) {
      add({h0, x1, x2, x3},
          {RandomMat(&rng, 1.0),
           RandomMat(&rng, 1.0),
           RandomMat(&rng, 1.0),
           RandomMat(&rng, 1.0)});
    }
  }
  if (ego_only_groups) {
    for (int64_t g = 3; g < 5; ++g) {
      const Key h0{'h', g, 0};
      s.x[h0] = RandomVec(&rng);
      add({h0, x1}, {RandomMat(&rng, 1.0), RandomMat(&rng, 1.0)});
      add({h0, g == 3 ? x2 : x3}, {RandomMat(&rng, 1.0), RandomMat(&rng, 1.0)});
    }
  }
  return s;
}

// Builds the window (it copies the blocks' values) and the groups (one per
// object index of the h blocks).
std::vector<Marginalizer::Group> BuildMergeWindow(const MergeScene& s,
                                                  Window* w) {
  for (const auto& [key, v] : s.x)
    w->AddBlock(key, Module::kEstimation, 0, 2, v.data());
  int64_t n = 0;
  for (const auto& [key, v] : s.x)
    if (key.symbol == 'h') n = std::max(n, key.i + 1);
  std::vector<Marginalizer::Group> groups(n);
  for (int64_t g = 0; g < n; ++g) groups[g].keys = {Key{'h', g, 0}};
  for (const auto& [f, keys] : s.factors) {
    const ceres::ResidualBlockId id =
        w->AddFactor(Module::kEstimation, new LinearCost(f), nullptr, keys);
    if (keys[0].symbol == 'h') groups[keys[0].i].factors.push_back(id);
  }
  return groups;
}

// Two windows built alike from a scene, marginalised by groups without
// (plain) and with (merged) Options::merge_shared_blocks.
struct MergeRun {
  Window plain, merged;
  std::vector<Marginalizer::Report> plain_reports, merged_reports;
  size_t num_groups = 0;
};

void RunMerge(const MergeScene& s,
              MergeRun* run,
              bool merged_cost_constant = true) {
  const auto plain_groups = BuildMergeWindow(s, &run->plain);
  const auto merged_groups = BuildMergeWindow(s, &run->merged);
  run->num_groups = plain_groups.size();
  Marginalizer::Options mo;
  mo.merge_shared_blocks = true;
  mo.merged_cost_constant = merged_cost_constant;
  std::string error;
  ASSERT_TRUE(Marginalizer().MarginalizeGroups(
      plain_groups, &run->plain, &run->plain_reports, &error))
      << error;
  ASSERT_TRUE(Marginalizer(mo).MarginalizeGroups(
      merged_groups, &run->merged, &run->merged_reports, &error))
      << error;
}

// The priors' cost (with their constants), gradient and Gauss-Newton
// Hessian over all blocks of the scene, at the window's current values.
void PriorSystem(const Window& w,
                 const std::vector<Marginalizer::Report>& reports,
                 const MergeScene& s,
                 double* cost,
                 Eigen::MatrixXd* H,
                 Eigen::VectorXd* g,
                 int* entries) {
  std::map<Key, int> index;
  for (const auto& [key, v] : s.x) {
    const int n = static_cast<int>(index.size());
    index[key] = 2 * n;
  }
  const int n = 2 * static_cast<int>(index.size());
  *cost = 0.0;
  *entries = 0;
  H->setZero(n, n);
  g->setZero(n);
  for (const Marginalizer::Report& r : reports) {
    if (r.prior == nullptr) continue;
    const std::vector<Key>& keys = w.Factor(r.prior)->keys;
    const int rows = PriorOf(w, r.prior)->num_residuals();
    Eigen::VectorXd res(rows);
    std::vector<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> jac(
        keys.size(), Eigen::Matrix<double, -1, -1, Eigen::RowMajor>(rows, 2));
    std::vector<double*> jp;
    for (auto& j : jac) jp.push_back(j.data());
    double c = 0.0;
    ASSERT_TRUE(w.problem().EvaluateResidualBlock(
        r.prior, false, &c, res.data(), jp.data()));
    *cost += c;
    *entries += rows * 2 * static_cast<int>(keys.size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, n);
    for (size_t b = 0; b < keys.size(); ++b)
      J.middleCols(index.at(keys[b]), 2) = jac[b];
    *H += J.transpose() * J;
    *g += J.transpose() * res;
  }
}

// The priors of run.plain and run.merged are the same function: cost with
// its constant, gradient and Hessian at the linearisation point and at two
// random moves of the windows' blocks; merged has fewer Jacobian entries.
// With `constant` set the merged cost is instead the plain one less that
// constant (the same at every trial).
void ExpectSameFunction(const MergeScene& s,
                        const MergeRun& run,
                        double constant = 0.0) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    // Trial 0 at the linearisation point, then random moves.
    if (trial > 0) {
      for (const auto& [key, v] : s.x) {
        if (!run.plain.Has(key)) continue;
        const Vec2 d = RandomVec(&rng);
        Eigen::Map<Vec2>(run.plain.Data(key)) += d;
        Eigen::Map<Vec2>(run.merged.Data(key)) += d;
      }
    }
    double cp, cm;
    Eigen::MatrixXd Hp, Hm;
    Eigen::VectorXd gp, gm;
    int ep, em;
    PriorSystem(run.plain, run.plain_reports, s, &cp, &Hp, &gp, &ep);
    PriorSystem(run.merged, run.merged_reports, s, &cm, &Hm, &gm, &em);
    EXPECT_NEAR(cm + constant, cp, 1e-10 * cp) << "trial " << trial;
    EXPECT_LT((Hm - Hp).norm(), 1e-10 * Hp.norm()) << "trial " << trial;
    EXPECT_LT((gm - gp).norm(), 1e-10 * (1.0 + gp.norm())) << "trial " << trial;
    EXPECT_LT(em, ep);
  }
}

// Options::merge_shared_blocks: the same function of the blocks (cost with
// its constant, gradient, Hessian) at the linearisation point and away from
// it, in fewer Jacobian entries; the object priors lose the rows over x
// alone, which go to one prior over x1..x3; a group with nothing of its own
// to keep rows for stays whole (the rank-deficient own part, an object's
// gauge, is test/estimation's MergedEgoPriorKeepsTheWindowFunction).
TEST(MarginalizeGroups, MergingTheSharedBlocksKeepsTheFunction) {
  const MergeScene s = MakeMergeScene();
  MergeRun run;
  RunMerge(s, &run);
  if (HasFatalFailure()) return;
  const Window& plain = run.plain;
  const Window& merged = run.merged;
  const auto& plain_reports = run.plain_reports;
  const auto& merged_reports = run.merged_reports;
  ASSERT_EQ(plain_reports.size(), 3u);
  ASSERT_EQ(merged_reports.size(), 4u);
  const Key x1{'x', 1}, x2{'x', 2}, x3{'x', 3};
  // Each group prior has rank 4 over its 8 dimensions (6 rows over h(g, 0),
  // h(g, 1) and x, less the 2 of h(g, 0)). Groups 0 and 1 keep 2 rows over
  // h(g, 1) and x (their own part is certified, Cholesky); group 2's own
  // block has no information (it is only in a factor with a zero Jacobian
  // for it), nothing to split by: its prior stays whole. The merged prior
  // over x1..x3 gets rank 2 + 2.
  for (int g = 0; g < 2; ++g) {
    ASSERT_NE(merged_reports[g].prior, nullptr);
    EXPECT_EQ(PriorOf(merged, merged_reports[g].prior)->num_residuals(), 2);
    EXPECT_EQ(merged.Factor(merged_reports[g].prior)->keys,
              (std::vector<Key>{Key{'h', g, 1}, x1, x2, x3}));
    EXPECT_STREQ(merged_reports[g].square_root, "split cholesky");
  }
  EXPECT_EQ(PriorOf(merged, merged_reports[2].prior)->num_residuals(),
            PriorOf(plain, plain_reports[2].prior)->num_residuals());
  EXPECT_EQ(merged.Factor(merged_reports[2].prior)->keys,
            plain.Factor(plain_reports[2].prior)->keys);
  EXPECT_EQ(merged.Factor(merged_reports[3].prior)->keys,
            (std::vector<Key>{x1, x2, x3}));
  const MarginalPriorFactor* shared = PriorOf(merged, merged_reports[3].prior);
  const Eigen::MatrixXd Hs = shared->Hessian();
  EXPECT_EQ(Eigen::FullPivLU<Eigen::MatrixXd>(Hs).setThreshold(1e-9).rank(), 4);

  ExpectSameFunction(s, run);
}

// As above with groups whose parts over x alone have full rank (two more
// factors over h(g, 0) and x1..x3 each: 10 rows over 8 dimensions beyond
// h(g, 0)), so that the moved constants take the certified path
// (SquareRootConstant's refinement instead of a square root). The merged
// prior is then below the moved constants (its rank 6 is less than the
// groups' 2 x 6): a row of zeros keeps the rest.
TEST(MarginalizeGroups, FullRankSharedPartsKeepTheFunction) {
  const MergeScene s = MakeMergeScene(false, /*shared_factors=*/2);
  MergeRun run;
  RunMerge(s, &run);
  if (HasFatalFailure()) return;
  const Window& merged = run.merged;
  const auto& merged_reports = run.merged_reports;
  ASSERT_EQ(merged_reports.size(), 4u);
  // Group 2's own block has no information (as above): it stays whole.
  for (int g = 0; g < 2; ++g) {
    EXPECT_STREQ(merged_reports[g].square_root, "split cholesky") << g;
  }
  ASSERT_NE(merged_reports[3].prior, nullptr);
  EXPECT_STREQ(merged_reports[3].square_root, "cholesky");
  const MarginalPriorFactor* shared = PriorOf(merged, merged_reports[3].prior);
  ASSERT_EQ(shared->num_residuals(), 7);  // rank 6 and the constant's row
  EXPECT_EQ(shared->jacobian().row(6).norm(), 0.0);
  EXPECT_GT(shared->r0()[6], 0.0);
  ExpectSameFunction(s, run);
}

// Groups whose priors are over shared blocks only move whole into the
// merged prior (no prior of their own is left). Here the shared parts'
// ranks add up to more than dim(x) (2 + 2 + 2 + 2 > 6), so the merged
// prior alone is below the moved constants: its constant row is needed.
TEST(MarginalizeGroups, GroupsWithOnlySharedBlocksMoveWhole) {
  const MergeScene s = MakeMergeScene(/*ego_only_groups=*/true);
  MergeRun run;
  RunMerge(s, &run);
  if (HasFatalFailure()) return;
  ASSERT_EQ(run.num_groups, 5u);
  const Window& plain = run.plain;
  const Window& merged = run.merged;
  const auto& plain_reports = run.plain_reports;
  const auto& merged_reports = run.merged_reports;
  ASSERT_EQ(merged_reports.size(), 6u);
  const Key x1{'x', 1}, x2{'x', 2}, x3{'x', 3};
  ASSERT_NE(plain_reports[3].prior, nullptr);
  EXPECT_EQ(plain.Factor(plain_reports[3].prior)->keys,
            (std::vector<Key>{x1, x2}));
  EXPECT_EQ(plain.Factor(plain_reports[4].prior)->keys,
            (std::vector<Key>{x1, x3}));
  for (int g = 3; g < 5; ++g) {
    EXPECT_EQ(merged_reports[g].prior, nullptr);
    EXPECT_EQ(merged_reports[g].prior_rank, 0);
  }
  ASSERT_NE(merged_reports[5].prior, nullptr);
  const MarginalPriorFactor* shared = PriorOf(merged, merged_reports[5].prior);
  ASSERT_EQ(shared->num_residuals(), 7);  // rank 6 and the constant's row
  EXPECT_EQ(shared->jacobian().row(6).norm(), 0.0);
  EXPECT_GT(shared->r0()[6], 0.0);
  ExpectSameFunction(s, run);
}

// Options::merged_cost_constant off (the estimator's choice): the merged
// priors have no row of zeros, each its minimum 0, and are the plain priors'
// function less a constant: the same gradient and Hessian everywhere and the
// same cost differences. The constant is what the constant rows of the runs
// with it hold (the groups' moved constants beyond the shared prior's own),
// in both scenes where that row is needed.
TEST(MarginalizeGroups, WithoutTheMergedConstantOnlyTheCostShifts) {
  for (bool ego_only_groups : {false, true}) {
    SCOPED_TRACE(ego_only_groups ? "ego-only groups"
                                 : "full-rank shared parts");
    const MergeScene s =
        MakeMergeScene(ego_only_groups, ego_only_groups ? 0 : 2);
    MergeRun with, without;
    RunMerge(s, &with);
    RunMerge(s, &without, /*merged_cost_constant=*/false);
    if (HasFatalFailure()) return;
    ASSERT_EQ(with.merged_reports.size(), without.merged_reports.size());
    const Marginalizer::Report& shared_with = with.merged_reports.back();
    const Marginalizer::Report& shared_without = without.merged_reports.back();
    ASSERT_NE(shared_with.prior, nullptr);
    ASSERT_NE(shared_without.prior, nullptr);
    const MarginalPriorFactor* a = PriorOf(with.merged, shared_with.prior);
    const MarginalPriorFactor* b =
        PriorOf(without.merged, shared_without.prior);
    // With the constant: rank 6 and the constant's row; without: rank 6.
    ASSERT_EQ(a->num_residuals(), 7);
    EXPECT_EQ(b->num_residuals(), 6);
    EXPECT_EQ(shared_without.prior_rank, 6);
    const double row = a->r0()[6];
    ASSERT_GT(row, 0.0);
    // The groups' own rows are the same in both.
    for (size_t g = 0; g + 1 < with.merged_reports.size(); ++g) {
      EXPECT_EQ(with.merged_reports[g].prior_rank,
                without.merged_reports[g].prior_rank)
          << g;
    }
    // The cost is lower by what the row held (cost = |r|^2 / 2).
    ExpectSameFunction(s, without, 0.5 * row * row);
  }
}

}  // namespace
}  // namespace dynojepp
