// SchurLmSolve's chain preconditioner (graph/schur_lm.h, issue #8): each
// chain's F blocks preconditioned together over their envelope instead of
// block by block (Ceres' JACOBI).
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "ceres/sized_cost_function.h"
#include "ceres/solver.h"
#include "dynojepp/graph/schur_lm.h"
#include "dynojepp/graph/window.h"
#include "gtest/gtest.h"
#include "window_values.h"

namespace dynojepp {
namespace {

// r = s (x_b - x_a - d) over two 3-vectors.
class DifferenceCost : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  DifferenceCost(const Eigen::Vector3d& d, double s) : d_(d), s_(s) {}
  bool Evaluate(double const* const* x,
                double* r,
                double** jacobians) const override {
    for (int i = 0; i < 3; ++i) r[i] = s_ * (x[1][i] - x[0][i] - d_[i]);
    for (int b = 0; b < 2; ++b) {
      if (jacobians == nullptr || jacobians[b] == nullptr) continue;
      for (int i = 0; i < 9; ++i) jacobians[b][i] = 0.0;
      for (int i = 0; i < 3; ++i) jacobians[b][4 * i] = b == 0 ? -s_ : s_;
    }
    return true;
  }

 private:
  Eigen::Vector3d d_;
  double s_;
};

// r = s (x - m) over one 3-vector.
class PriorCost : public ceres::SizedCostFunction<3, 3> {
 public:
  PriorCost(const Eigen::Vector3d& m, double s) : m_(m), s_(s) {}
  bool Evaluate(double const* const* x,
                double* r,
                double** jacobians) const override {
    for (int i = 0; i < 3; ++i) r[i] = s_ * (x[0][i] - m_[i]);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < 9; ++i) jacobians[0][i] = 0.0;
      for (int i = 0; i < 3; ++i) jacobians[0][4 * i] = s_;
    }
    return true;
  }

 private:
  Eigen::Vector3d m_;
  double s_;
};

// Two chains of 3-vectors ('c', 0..29 and 'd', 0..9; block k at frame k)
// held together by stiff differences between neighbours and a weak prior
// on their first block, like an object's motions under its smoothing
// factors. Each chain block has a point ('p') tied to it, with a prior: the
// points, of degree one, are the eliminated blocks, so every chain block is
// an F block. The blocks start off the minimum. `chains`: SetChain on them.
void BuildChains(Window* w, std::vector<Key>* variable, bool chains) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  auto noise = [&]() { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
  variable->clear();
  int point = 0;
  for (char symbol : {'c', 'd'}) {
    const int length = symbol == 'c' ? 30 : 10;
    for (int k = 0; k < length; ++k) {
      const Eigen::Vector3d init = 0.3 * noise();
      const Key key{symbol, k};
      w->AddBlock(key, Module::kEstimation, k, 3, init.data());
      variable->push_back(key);
      if (chains) {
        ASSERT_TRUE(w->SetChain(key, symbol == 'c' ? 0 : 1));
      }
      if (k == 0) {
        w->AddFactor(Module::kEstimation,
                     new PriorCost(Eigen::Vector3d::Zero(), 0.1),
                     nullptr,
                     std::vector<Key>{key});
      } else {
        w->AddFactor(Module::kEstimation,
                     new DifferenceCost(Eigen::Vector3d(0.1, 0.0, 0.02), 30.0),
                     nullptr,
                     std::vector<Key>{{symbol, k - 1}, key});
      }
      const Key p{'p', point++};
      const Eigen::Vector3d p_init = 0.3 * noise();
      w->AddBlock(p, Module::kEstimation, k, 3, p_init.data());
      variable->push_back(p);
      w->AddFactor(Module::kEstimation,
                   new DifferenceCost(0.05 * noise(), 1.0),
                   nullptr,
                   std::vector<Key>{key, p});
      w->AddFactor(Module::kEstimation,
                   new PriorCost(0.2 * noise(), 1.0),
                   nullptr,
                   std::vector<Key>{p});
    }
  }
}

ceres::Solver::Options CgOptions() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::ITERATIVE_SCHUR;
  o.preconditioner_type = ceres::JACOBI;
  o.jacobi_scaling = false;
  o.logging_type = ceres::SILENT;
  o.max_num_iterations = 30;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.eta = 1e-10;
  o.max_linear_solver_iterations = 1000;
  return o;
}

int CgIterations(const ceres::Solver::Summary& s) {
  int total = 0;
  for (const ceres::IterationSummary& it : s.iterations)
    total += it.linear_solver_iterations;
  return total;
}

using testing_util::WindowValues;

// The chains' CG needs a fraction of JACOBI's iterations, and both reach
// the minimum of the exact solver (the envelope Cholesky of the whole
// problem, SchurLm's exact path).
TEST(ChainPreconditioner, FewerCgIterationsToTheExactMinimum) {
  Window exact, jacobi, chained;
  std::vector<Key> v_exact, v_jacobi, v_chained;
  BuildChains(&exact, &v_exact, true);
  BuildChains(&jacobi, &v_jacobi, true);
  BuildChains(&chained, &v_chained, true);
  ceres::Solver::Options exact_options = CgOptions();
  exact_options.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Summary s_exact, s_jacobi, s_chained;
  SchurLmSolve(exact_options, &exact, v_exact, &s_exact);
  SchurLmSolve(CgOptions(),
               &jacobi,
               v_jacobi,
               &s_jacobi,
               true,
               nullptr,
               false,
               /*chain_preconditioner=*/false);
  SchurLmSolve(CgOptions(),
               &chained,
               v_chained,
               &s_chained,
               true,
               nullptr,
               false,
               /*chain_preconditioner=*/true);
  ASSERT_TRUE(s_exact.IsSolutionUsable()) << s_exact.message;
  ASSERT_TRUE(s_jacobi.IsSolutionUsable()) << s_jacobi.message;
  ASSERT_TRUE(s_chained.IsSolutionUsable()) << s_chained.message;
  const int it_jacobi = CgIterations(s_jacobi);
  const int it_chained = CgIterations(s_chained);
  // With the chain blocks' whole F^T F + D_F as the preconditioner, only
  // the points' elimination (a block-diagonal correction of weight ~1
  // against the chains' 900) is left to CG.
  std::cout << "CG iterations: chained " << it_chained << ", JACOBI "
            << it_jacobi << "\n";
  EXPECT_LT(4 * it_chained, it_jacobi)
      << "chained " << it_chained << ", JACOBI " << it_jacobi;
  const std::vector<double> x = WindowValues(exact, v_exact);
  const std::vector<double> xj = WindowValues(jacobi, v_jacobi);
  const std::vector<double> xc = WindowValues(chained, v_chained);
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(xj[i], x[i], 1e-8) << i;
    EXPECT_NEAR(xc[i], x[i], 1e-8) << i;
  }
  EXPECT_NEAR(
      s_chained.final_cost, s_exact.final_cost, 1e-10 * s_exact.final_cost);
}

// Without chains in the window (or with chains of one block) the option
// changes nothing: bit for bit JACOBI.
TEST(ChainPreconditioner, WithoutChainsIsJacobiBitForBit) {
  for (bool one_block_chains : {false, true}) {
    Window a, b;
    std::vector<Key> va, vb;
    BuildChains(&a, &va, false);
    BuildChains(&b, &vb, false);
    if (one_block_chains) {
      ASSERT_TRUE(b.SetChain({'c', 3}, 0));
      ASSERT_TRUE(b.SetChain({'d', 3}, 1));
      // An eliminated block alone in its chain stays eliminated.
      ASSERT_TRUE(b.SetChain({'p', 3}, 2));
    }
    ceres::Solver::Options o = CgOptions();
    o.eta = 0.1;
    ceres::Solver::Summary sa, sb;
    SchurLmSolve(o, &a, va, &sa, true, nullptr, false, false);
    SchurLmSolve(o, &b, vb, &sb, true, nullptr, false, true);
    ASSERT_TRUE(sa.IsSolutionUsable());
    ASSERT_EQ(sa.iterations.size(), sb.iterations.size());
    for (size_t i = 0; i < sa.iterations.size(); ++i) {
      EXPECT_EQ(sa.iterations[i].linear_solver_iterations,
                sb.iterations[i].linear_solver_iterations);
      EXPECT_EQ(sa.iterations[i].cost, sb.iterations[i].cost);
    }
    EXPECT_EQ(WindowValues(a, va), WindowValues(b, vb));
  }
}

TEST(ChainPreconditioner, WindowSetChain) {
  Window w;
  const double x[3] = {0, 0, 0};
  w.AddBlock({'c', 0}, Module::kEstimation, 0, 3, x);
  EXPECT_EQ(w.Find({'c', 0})->chain, -1);
  EXPECT_TRUE(w.SetChain({'c', 0}, 4));
  EXPECT_EQ(w.Find({'c', 0})->chain, 4);
  EXPECT_FALSE(w.SetChain({'c', 0}, -2));
  EXPECT_EQ(w.Find({'c', 0})->chain, 4);
  EXPECT_FALSE(w.SetChain({'c', 1}, 0));  // unknown key
  EXPECT_TRUE(w.SetChain({'c', 0}, -1));
  EXPECT_EQ(w.Find({'c', 0})->chain, -1);
}

}  // namespace
}  // namespace dynojepp
