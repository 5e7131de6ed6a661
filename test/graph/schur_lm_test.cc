#include "dynojepp/graph/schur_lm.h"

#include <cmath>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres/sized_cost_function.h"
#include "ceres/solver.h"
#include "dynojepp/factors/static_point_factor.h"
#include "gtest/gtest.h"
#include "pose_chain.h"
#include "window_values.h"

namespace dynojepp {
namespace {

// A small bundle-adjustment window: a chain of 8 poses (odometry), 40
// static points each seen from 3-8 poses (StaticPointFactor; Huber loss,
// every third a TolerantLoss; a tenth of the observations are outliers in
// the losses' robust region), the first
// pose constant, and two held blocks (poses 'q' outside the stage: a factor
// to the last pose, one between the two). Every block starts off its
// truth.
void BuildScene(Window* w, std::vector<Key>* variable) {
  std::mt19937 rng(7);
  testing_util::AddPoseChain(8, 0.5, &rng, w);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> first(0, 5), count(3, 8);
  std::vector<SE3d> poses;
  for (int k = 0; k < 8; ++k)
    poses.push_back(SE3d::FromArray(w->Data({'x', k})));
  int obs = 0;
  for (int j = 0; j < 40; ++j) {
    const Eigen::Vector3d truth(
        2.0 + 4.0 * std::abs(n(rng)), 2.0 * n(rng), 0.5 * n(rng));
    const Eigen::Vector3d init =
        truth + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Key l{'l', j};
    w->AddBlock(l, Module::kEstimation, 0, 3, init.data());
    const int k0 = first(rng);
    const int k1 = std::min(8, k0 + count(rng));
    for (int k = k0; k < k1; ++k) {
      Eigen::Vector3d z = poses[k].inverse() * truth +
                          0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      if (++obs % 10 == 0) z += Eigen::Vector3d(0.3, -0.2, 0.1);
      // Every third observation with a TolerantLoss, whose rho'' > 0 takes
      // the corrector's second-order term (Huber's rho'' <= 0 does not).
      ceres::LossFunction* loss = obs % 3 == 0
                                      ? static_cast<ceres::LossFunction*>(
                                            new ceres::TolerantLoss(2.0, 1.0))
                                      : new ceres::HuberLoss(1.0);
      w->AddFactor(
          Module::kEstimation,
          StaticPointFactor::Create(z, 50.0 * Eigen::Matrix3d::Identity()),
          loss,
          std::vector<Key>{{'x', k}, l});
    }
  }
  const double q[7] = {0, 0, 0, 1, 0, 0, 0};
  w->AddBlock({'q', 0}, Module::kPlanning, 0, 7, q, SharedSE3Manifold());
  w->AddFactor(Module::kPlanning,
               OdometryFactor::Create(SE3d(), Matrix6d::Identity()),
               nullptr,
               std::vector<Key>{{'x', 7}, {'q', 0}});
  // A factor on held blocks alone: the fixed cost.
  const double q1[7] = {0.3, 0, 0, 1, 0, 0, 0};
  w->AddBlock({'q', 1}, Module::kPlanning, 0, 7, q1, SharedSE3Manifold());
  w->AddFactor(Module::kPlanning,
               OdometryFactor::Create(SE3d(), Matrix6d::Identity()),
               nullptr,
               std::vector<Key>{{'q', 0}, {'q', 1}});
  w->SetConstant({'x', 0});
  variable->clear();
  for (const Key& key : w->Keys())
    if (key.symbol != 'q' && !w->IsConstant(key)) variable->push_back(key);
}

ceres::Solver::Options Options() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::ITERATIVE_SCHUR;
  o.preconditioner_type = ceres::JACOBI;
  o.jacobi_scaling = false;
  o.logging_type = ceres::SILENT;
  o.max_num_iterations = 6;
  o.function_tolerance = 0.0;
  o.gradient_tolerance = 0.0;
  o.parameter_tolerance = 0.0;
  // CG to convergence: both solvers then take the exact LM step.
  o.eta = 1e-14;
  o.max_linear_solver_iterations = 500;
  return o;
}

// The scene twice: `ours` for SchurLmSolve over `variable`, `theirs` for
// ceres::Solve with the held blocks constant (the same stage).
struct Twin {
  Twin() {
    std::vector<Key> unused;
    BuildScene(&ours, &variable);
    BuildScene(&theirs, &unused);
    theirs.SetConstant({'q', 0});
    theirs.SetConstant({'q', 1});
  }
  // SchurLmSolve on ours and ceres::Solve on theirs with `options`; both
  // usable.
  void Solve(const ceres::Solver::Options& options,
             ceres::Solver::Summary* ours_summary,
             ceres::Solver::Summary* theirs_summary,
             bool first_candidate_jacobians = false) {
    SchurLmSolve(options,
                 &ours,
                 variable,
                 ours_summary,
                 /*fixed_factors=*/true,
                 /*workspace=*/nullptr,
                 first_candidate_jacobians);
    ceres::Solve(options, &theirs.problem(), theirs_summary);
    ASSERT_TRUE(ours_summary->IsSolutionUsable()) << ours_summary->message;
    ASSERT_TRUE(theirs_summary->IsSolutionUsable()) << theirs_summary->message;
  }
  // Every block of the two windows within `tolerance`.
  void ExpectSameBlocks(double tolerance) const {
    for (const Key& key : ours.Keys()) {
      const BlockInfo* info = ours.Find(key);
      for (int i = 0; i < info->size; ++i)
        EXPECT_NEAR(ours.Data(key)[i], theirs.Data(key)[i], tolerance)
            << KeyToString(key);
    }
  }
  Window ours, theirs;
  std::vector<Key> variable;
};

// Iteration by iteration the same steps taken, and the costs and
// trust-region radii to round-off.
void ExpectSameIterations(const ceres::Solver::Summary& ours,
                          const ceres::Solver::Summary& theirs) {
  ASSERT_EQ(ours.iterations.size(), theirs.iterations.size());
  for (size_t i = 0; i < ours.iterations.size(); ++i) {
    const ceres::IterationSummary& x = ours.iterations[i];
    const ceres::IterationSummary& y = theirs.iterations[i];
    EXPECT_EQ(x.step_is_successful, y.step_is_successful) << i;
    EXPECT_NEAR(x.cost, y.cost, 1e-9 * y.cost) << i;
    EXPECT_NEAR(x.trust_region_radius,
                y.trust_region_radius,
                1e-6 * y.trust_region_radius)
        << i;
  }
}

// Every iteration's cost and trust-region radius agree with Ceres' to
// round-off, as do the final blocks; the held block and the constant pose
// are not moved; the fixed cost is the held factor's.
void ExpectIteratesAsCeres(const ceres::Solver::Options& options,
                           bool first_candidate_jacobians = false) {
  Twin t;
  ceres::Solver::Summary ours, ceres_summary;
  ASSERT_NO_FATAL_FAILURE(
      t.Solve(options, &ours, &ceres_summary, first_candidate_jacobians));
  EXPECT_NEAR(ours.fixed_cost,
              ceres_summary.fixed_cost,
              1e-12 * ceres_summary.fixed_cost);
  EXPECT_GT(ours.fixed_cost, 0.0);
  EXPECT_NEAR(ours.initial_cost,
              ceres_summary.initial_cost,
              1e-12 * ceres_summary.initial_cost);
  ASSERT_GE(ours.iterations.size(), 6u);
  ExpectSameIterations(ours, ceres_summary);
  EXPECT_LT(ours.final_cost, 0.5 * ours.initial_cost);
  EXPECT_NEAR(ours.final_cost,
              ceres_summary.final_cost,
              1e-9 * ceres_summary.final_cost);
  EXPECT_EQ(ours.num_successful_steps, ceres_summary.num_successful_steps);
  EXPECT_EQ(ours.num_unsuccessful_steps, ceres_summary.num_unsuccessful_steps);
  t.ExpectSameBlocks(1e-8);
  const double identity[7] = {0, 0, 0, 1, 0, 0, 0};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(t.ours.Data({'q', 0})[i], identity[i]);
}

// The same problem and algorithm as Ceres' LM with ITERATIVE_SCHUR, with CG
// solved to convergence.
TEST(SchurLm, IteratesAsCeres) {
  ExpectIteratesAsCeres(Options());
  // The first candidate evaluated with its Jacobians: the same iterates.
  ExpectIteratesAsCeres(Options(), /*first_candidate_jacobians=*/true);
}

// With an exact linear solver SchurLm factors J^T J + D over its envelope
// (no eliminated blocks); the steps are Ceres' for each of them. The
// scene's program order (poses, then points with their observations) is
// not a band, so the envelope reaches far.
TEST(SchurLm, ExactSolversIterateAsCeres) {
  for (ceres::LinearSolverType type : {ceres::SPARSE_SCHUR,
                                       ceres::DENSE_SCHUR,
                                       ceres::DENSE_QR,
                                       ceres::SPARSE_NORMAL_CHOLESKY}) {
    SCOPED_TRACE(ceres::LinearSolverTypeToString(type));
    ceres::Solver::Options options = Options();
    options.linear_solver_type = type;
    ASSERT_TRUE(SchurLmSupports(options));
    ExpectIteratesAsCeres(options);
  }
  ceres::Solver::Options cgnr = Options();
  cgnr.linear_solver_type = ceres::CGNR;
  EXPECT_FALSE(SchurLmSupports(cgnr));
}

// Without the fixed factors SchurLm solves the stage's own factors, as
// ceres::Solve on Window::SubProblem: fixed cost 0, the same costs.
TEST(SchurLm, WithoutFixedFactorsSolvesAsTheSubProblem) {
  Twin t;
  ceres::Solver::Options options = Options();
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  ceres::Solver::Summary ours, ceres_summary;
  SchurLmSolve(options, &t.ours, t.variable, &ours, /*fixed_factors=*/false);
  const std::unique_ptr<ceres::Problem> sub = t.theirs.SubProblem(t.variable);
  ceres::Solve(options, sub.get(), &ceres_summary);
  ASSERT_TRUE(ours.IsSolutionUsable()) << ours.message;
  ASSERT_TRUE(ceres_summary.IsSolutionUsable()) << ceres_summary.message;
  EXPECT_EQ(ours.fixed_cost, 0.0);
  EXPECT_EQ(ceres_summary.fixed_cost, 0.0);
  EXPECT_NEAR(ours.initial_cost,
              ceres_summary.initial_cost,
              1e-12 * ceres_summary.initial_cost);
  EXPECT_NEAR(ours.final_cost,
              ceres_summary.final_cost,
              1e-9 * ceres_summary.final_cost);
  ASSERT_EQ(ours.iterations.size(), ceres_summary.iterations.size());
  t.ExpectSameBlocks(1e-8);
}

// A workspace keeps only capacity: a sequence of solves of different stages
// and linear solvers (CG over every block, an exact solve of the points
// alone, CG over the poses alone, CG over the poses and half the points, an
// exact solve over every block) through one workspace is, solve by solve,
// bit for bit the sequence with a fresh workspace each time.
TEST(SchurLm, WorkspaceReuseSolvesAsFresh) {
  Window a, b;
  std::vector<Key> variable, unused;
  BuildScene(&a, &variable);
  BuildScene(&b, &unused);
  std::vector<Key> points, poses, some;
  for (const Key& key : variable) {
    (key.symbol == 'l' ? points : poses).push_back(key);
    if (key.symbol != 'l' || key.i % 2 == 0) some.push_back(key);
  }
  ASSERT_FALSE(points.empty());
  ASSERT_FALSE(poses.empty());
  ceres::Solver::Options cg = Options();
  cg.eta = 0.1;  // inexact CG: the iterates depend on every bit
  cg.max_num_iterations = 3;
  ceres::Solver::Options exact = Options();
  exact.linear_solver_type = ceres::SPARSE_SCHUR;
  exact.max_num_iterations = 3;
  const struct {
    const ceres::Solver::Options* options;
    const std::vector<Key>* stage;
    bool fixed_factors;
  } solves[] = {{&cg, &variable, true},
                {&exact, &points, false},
                {&cg, &poses, true},
                {&cg, &some, true},
                {&exact, &variable, true}};
  SchurLmWorkspace workspace;
  for (size_t i = 0; i < std::size(solves); ++i) {
    ceres::Solver::Summary reused, fresh;
    SchurLmSolve(*solves[i].options,
                 &a,
                 *solves[i].stage,
                 &reused,
                 solves[i].fixed_factors,
                 &workspace);
    SchurLmSolve(*solves[i].options,
                 &b,
                 *solves[i].stage,
                 &fresh,
                 solves[i].fixed_factors);
    ASSERT_TRUE(reused.IsSolutionUsable()) << i << reused.message;
    EXPECT_EQ(reused.initial_cost, fresh.initial_cost) << i;
    EXPECT_EQ(reused.final_cost, fresh.final_cost) << i;
    ASSERT_EQ(reused.iterations.size(), fresh.iterations.size()) << i;
    for (size_t k = 0; k < fresh.iterations.size(); ++k) {
      EXPECT_EQ(reused.iterations[k].cost, fresh.iterations[k].cost) << i;
      EXPECT_EQ(reused.iterations[k].linear_solver_iterations,
                fresh.iterations[k].linear_solver_iterations)
          << i;
    }
    EXPECT_GT(fresh.num_successful_steps, 1) << i;  // it moved
    for (const Key& key : a.Keys()) {
      const int n = a.Find(key)->size;
      EXPECT_EQ(std::vector<double>(a.Data(key), a.Data(key) + n),
                std::vector<double>(b.Data(key), b.Data(key) + n))
          << i << " " << KeyToString(key);
    }
  }
}

// With Ceres' default CG forcing (eta 0.1) the two inexact solvers need not
// take the same steps, but they reach the same minimum.
TEST(SchurLm, ConvergesToCeresMinimum) {
  Twin t;
  ceres::Solver::Options options = Options();
  options.eta = 0.1;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-14;
  ceres::Solver::Summary ours, ceres_summary;
  ASSERT_NO_FATAL_FAILURE(t.Solve(options, &ours, &ceres_summary));
  EXPECT_NEAR(ours.final_cost,
              ceres_summary.final_cost,
              1e-10 * ceres_summary.final_cost);
  t.ExpectSameBlocks(1e-6);
}

// A callback ends the solve at the accepted iterate (USER_SUCCESS), as with
// Ceres; the iteration summaries carry the cost changes the callbacks read.
TEST(SchurLm, CallbackEndsTheSolve) {
  struct StopAfter : ceres::IterationCallback {
    int n = 0;
    std::vector<double> changes;
    ceres::CallbackReturnType operator()(
        const ceres::IterationSummary& s) override {
      if (s.iteration > 0 && s.step_is_successful)
        changes.push_back(s.cost_change);
      return ++n > 2 ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                     : ceres::SOLVER_CONTINUE;
    }
  };
  Twin t;
  StopAfter ours_cb, ceres_cb;
  ceres::Solver::Options options = Options();
  options.callbacks = {&ours_cb};
  ceres::Solver::Summary ours, ceres_summary;
  SchurLmSolve(options, &t.ours, t.variable, &ours);
  options.callbacks = {&ceres_cb};
  options.update_state_every_iteration = true;
  ceres::Solve(options, &t.theirs.problem(), &ceres_summary);
  EXPECT_EQ(ours.termination_type, ceres::USER_SUCCESS);
  EXPECT_EQ(ceres_summary.termination_type, ceres::USER_SUCCESS);
  EXPECT_EQ(ours.iterations.size(), 3u);
  ASSERT_EQ(ours_cb.changes.size(), ceres_cb.changes.size());
  for (size_t i = 0; i < ours_cb.changes.size(); ++i)
    EXPECT_NEAR(ours_cb.changes[i],
                ceres_cb.changes[i],
                1e-9 * std::abs(ceres_cb.changes[i]));
  // One Jacobian fewer than Ceres: none at the iterate the callback ended at.
  EXPECT_EQ(ours.num_jacobian_evaluations + 1,
            ceres_summary.num_jacobian_evaluations);
  EXPECT_NEAR(ours.final_cost,
              ceres_summary.final_cost,
              1e-9 * ceres_summary.final_cost);
}

// Adds `extra` (owned by the window) on point l3 of a BuildScene window and
// holds the 'q' blocks, so that ceres::Solve on the whole problem solves the
// stage SchurLmSolve does.
void AddOnL3AndHold(ceres::CostFunction* extra, Window* w) {
  w->AddFactor(Module::kEstimation, extra, nullptr, std::vector<Key>{{'l', 3}});
  w->SetConstant({'q', 0});
  w->SetConstant({'q', 1});
}

// The values of the blocks `keys`, concatenated.
using testing_util::WindowValues;

// A cost that cannot be evaluated at the start, or whose Jacobian is not
// finite: FAILURE (as Ceres), the blocks as they were.
TEST(SchurLm, FailedEvaluationLeavesTheBlocks) {
  // r = x[0] - 1; returns false, or a NaN Jacobian entry.
  struct Bad : ceres::SizedCostFunction<1, 3> {
    explicit Bad(bool nan_jacobian) : nan_jacobian(nan_jacobian) {}
    bool Evaluate(double const* const* x,
                  double* r,
                  double** J) const override {
      if (!nan_jacobian) return false;
      r[0] = x[0][0] - 1.0;
      if (J != nullptr && J[0] != nullptr) {
        J[0][0] = 1.0;
        J[0][1] = std::nan("");
        J[0][2] = 0.0;
      }
      return true;
    }
    bool nan_jacobian;
  };
  for (const bool nan_jacobian : {false, true}) {
    for (const bool use_ceres : {false, true}) {
      Window a;
      std::vector<Key> variable;
      BuildScene(&a, &variable);
      AddOnL3AndHold(new Bad(nan_jacobian), &a);
      const std::vector<double> before = WindowValues(a, variable);
      ceres::Solver::Summary s;
      if (use_ceres) {
        ceres::Solve(Options(), &a.problem(), &s);
      } else {
        SchurLmSolve(Options(), &a, variable, &s);
      }
      EXPECT_EQ(s.termination_type, ceres::FAILURE)
          << nan_jacobian << use_ceres;
      // At once, as Ceres (not after five invalid steps).
      EXPECT_NE(s.message.find("evaluation failed"), std::string::npos)
          << s.message;
      EXPECT_EQ(s.iterations.size(), 0u) << s.message;
      EXPECT_EQ(before, WindowValues(a, variable)) << nan_jacobian << use_ceres;
    }
  }
}

// With first_candidate_jacobians the first step's candidate is evaluated
// with its Jacobians; when that step is rejected, the next step must come
// from the Jacobians at the iterate again. A block z with r = 10 (z^2 - 4) from
// z = 0.05, undamped: the first (Gauss-Newton) step overshoots to z ~ 40
// and is rejected; the iterates still follow Ceres'.
TEST(SchurLm, RejectedFirstStepIteratesAsCeres) {
  struct Square : ceres::SizedCostFunction<1, 1> {
    bool Evaluate(double const* const* x,
                  double* r,
                  double** J) const override {
      r[0] = 10.0 * (x[0][0] * x[0][0] - 4.0);
      if (J != nullptr && J[0] != nullptr) J[0][0] = 20.0 * x[0][0];
      return true;
    }
  };
  Twin t;
  const double z0 = 0.05;
  for (Window* w : {&t.ours, &t.theirs}) {
    w->AddBlock({'z', 0}, Module::kEstimation, 0, 1, &z0);
    w->AddFactor(
        Module::kEstimation, new Square, nullptr, std::vector<Key>{{'z', 0}});
  }
  t.variable.push_back({'z', 0});
  ceres::Solver::Options options = Options();
  options.initial_trust_region_radius = 1e6;
  options.max_num_iterations = 30;
  ceres::Solver::Summary ours, ceres_summary;
  ASSERT_NO_FATAL_FAILURE(t.Solve(options,
                                  &ours,
                                  &ceres_summary,
                                  /*first_candidate_jacobians=*/true));
  ASSERT_GE(ceres_summary.iterations.size(), 3u);
  ASSERT_FALSE(ceres_summary.iterations[1].step_is_successful);
  ExpectSameIterations(ours, ceres_summary);
  EXPECT_NEAR(ours.final_cost,
              ceres_summary.final_cost,
              1e-9 * ceres_summary.final_cost);
  t.ExpectSameBlocks(1e-8);
  // Steps were taken after the rejected one (iteration 0 counts as one).
  EXPECT_GE(ours.num_successful_steps, 3);
}

// With first_candidate_jacobians, a cost whose residual evaluates at the
// first candidate but whose Jacobian does not: the candidate is judged by
// its cost, taken, and the solve fails at the Jacobian evaluation after it,
// as Ceres' does (the blocks as they were), not retried as a failed step.
TEST(SchurLm, JacobianFailureAtTheFirstCandidateFailsAsCeres) {
  // r = x[0] - 1, whose Jacobian fails away from the start.
  struct FailsAway : ceres::SizedCostFunction<1, 3> {
    explicit FailsAway(double start) : start(start) {}
    bool Evaluate(double const* const* x,
                  double* r,
                  double** J) const override {
      r[0] = x[0][0] - 1.0;
      if (J == nullptr || J[0] == nullptr) return true;
      if (x[0][0] != start) return false;
      J[0][0] = 1.0;
      J[0][1] = J[0][2] = 0.0;
      return true;
    }
    double start;
  };
  for (const bool use_ceres : {false, true}) {
    Window a;
    std::vector<Key> variable;
    BuildScene(&a, &variable);
    AddOnL3AndHold(new FailsAway(a.Data({'l', 3})[0]), &a);
    const std::vector<double> before = WindowValues(a, variable);
    ceres::Solver::Summary s;
    if (use_ceres) {
      ceres::Solve(Options(), &a.problem(), &s);
    } else {
      SchurLmSolve(Options(),
                   &a,
                   variable,
                   &s,
                   /*fixed_factors=*/true,
                   /*workspace=*/nullptr,
                   /*first_candidate_jacobians=*/true);
    }
    EXPECT_EQ(s.termination_type, ceres::FAILURE) << use_ceres;
    EXPECT_NE(s.message.find("evaluation failed"), std::string::npos)
        << use_ceres << " " << s.message;
    // The first step was taken, not retried.
    EXPECT_EQ(s.num_unsuccessful_steps, 0) << use_ceres;
    EXPECT_GE(s.iterations.size(), 1u) << use_ceres;
    EXPECT_EQ(before, WindowValues(a, variable)) << use_ceres;
  }
}

}  // namespace
}  // namespace dynojepp
