#include "dynojepp/graph/directed_solver.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ceres/ceres.h"
#include "dynojepp/graph/schur_lm.h"
#include "dynojepp/graph/window.h"
#include "dynojepp/toy/policy_problems.h"
#include "dynojepp/toy/toy_graph.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// r = b - a - 1.
struct Step {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0] - T(1.0);
    return true;
  }
};

ToyGraph MakeGraph(const std::string& name) {
  return name == "line_1d" ? MakeLineToyGraph() : MakePoseChainToyGraph();
}

class DefaultPolicyTest : public ::testing::TestWithParam<std::string> {};

// The acceptance criterion of a directed solve (DESIGN.md §2): the estimate is
// the estimation-only optimum and the downstream blocks are first-order
// optimal given it. References are independent solves with tight tolerances.
TEST_P(DefaultPolicyTest, ReachesTheSequentialFixedPoint) {
  const ToyGraph graph = MakeGraph(GetParam());
  BlockValues reference;
  ASSERT_TRUE(SolveSequential(graph, &reference));

  ToyInstance instance(graph, Flow::kDirected);
  const SolveReport report = instance.Solve(TightSolverOptions());
  ASSERT_TRUE(report.usable()) << report.message;
  EXPECT_EQ(report.termination, ceres::CONVERGENCE) << report.message;
  EXPECT_EQ(report.policy, kDefaultDirectedPolicy);
  EXPECT_GT(report.iterations, 0);
  EXPECT_EQ(report.iterations,
            report.successful_steps + report.unsuccessful_steps);
  EXPECT_GE(report.rounds, 1);
  EXPECT_LE(report.final_cost, report.initial_cost);
  EXPECT_NE(report.BriefReport().find("rejected"), std::string::npos);

  EXPECT_LT(EstimationError(graph, instance.values(), reference), 1e-9);
  const double g0 = DownstreamGradient(graph, graph.InitialValues());
  const double g = DownstreamGradient(graph, instance.values());
  ASSERT_GT(g0, 1.0);
  EXPECT_LT(g / g0, 1e-8) << "gradient " << g << " initial " << g0;
}

INSTANTIATE_TEST_SUITE_P(Problems,
                         DefaultPolicyTest,
                         ::testing::Values("line_1d", "se3_chain"));

// The estimation-only and sequential references themselves: the estimate has
// zero gradient of the estimation cost.
TEST(DirectedSolverTest, ReferencesAreStationary) {
  for (const ToyGraph& graph : {MakeLineToyGraph(), MakePoseChainToyGraph()}) {
    BlockValues reference;
    ASSERT_TRUE(SolveSequential(graph, &reference));
    ToyInstance estimation(
        graph, Flow::kEstimationOnly, DirectedPolicy::kPlainLM, &reference);
    std::vector<double> gradient;
    double cost = 0.0;
    ASSERT_TRUE(estimation.problem().Evaluate(
        ceres::Problem::EvaluateOptions(), &cost, nullptr, &gradient, nullptr));
    for (double gi : gradient) EXPECT_LT(std::abs(gi), 1e-7) << graph.name();
    EXPECT_LT(DownstreamGradient(graph, reference), 1e-6) << graph.name();
  }
}

// The chosen policy against Ceres' defaults on the DESIGN toy, both with tight
// tolerances: plain LM rejects steps and stalls short of the fixed point
// (measured: 6 rejected, downstream 1.7e-5 off); the frozen-source merit
// rejects none and reaches it.
TEST(DirectedSolverTest,
     DefaultPolicyBeatsPlainLevenbergMarquardtOnTheLineToy) {
  const ToyGraph graph = MakeLineToyGraph();
  BlockValues reference;
  ASSERT_TRUE(SolveSequential(graph, &reference));

  ToyInstance plain(graph, Flow::kDirected, DirectedPolicy::kPlainLM);
  const SolveReport plain_report = plain.Solve(TightSolverOptions());
  ToyInstance chosen(graph, Flow::kDirected, kDefaultDirectedPolicy);
  const SolveReport chosen_report = chosen.Solve(TightSolverOptions());

  EXPECT_GT(plain_report.unsuccessful_steps, 0);
  EXPECT_EQ(chosen_report.unsuccessful_steps, 0);
  EXPECT_GT(DownstreamError(graph, plain.values(), reference), 1e-6);
  EXPECT_LT(DownstreamError(graph, chosen.values(), reference), 1e-8);
  EXPECT_GT(DownstreamGradient(graph, plain.values()), 1e-3);
  EXPECT_LT(DownstreamGradient(graph, chosen.values()), 1e-5);
}

TEST(DirectedSolverTest, EveryPolicyIsMeasured) {
  std::vector<PolicyMeasurement> m;
  ASSERT_TRUE(MeasurePolicies(MakeLineToyGraph(), &m));
  ASSERT_EQ(m.size(), 8u);  // 2 tolerance settings x 4 policies
  const std::string table = PolicyTable(m);
  for (const char* name : {"plain_lm",
                           "nonmonotonic",
                           "frozen_at_linearisation",
                           "frozen_per_solve"}) {
    EXPECT_NE(table.find(name), std::string::npos) << name;
  }
  for (const PolicyMeasurement& pm : m) {
    EXPECT_EQ(pm.report.iterations,
              pm.report.successful_steps + pm.report.unsuccessful_steps);
  }
}

TEST(DirectedSolverTest, PerLinearisationPolicyNeedsTheCallback) {
  DirectedSolver solver(DirectedPolicy::kFrozenAtLinearisation);
  double a = 0.0, b = 0.0;
  ceres::Problem problem;  // Not built with solver.ProblemOptions().
  problem.AddResidualBlock(
      solver.MakeDirected(
          new ceres::AutoDiffCostFunction<Step, 1, 1, 1>(new Step), {0}),
      nullptr,
      &a,
      &b);
  const SolveReport report = solver.Solve(solver.SolverOptions(), &problem);
  EXPECT_FALSE(report.usable());
  EXPECT_NE(report.message.find("ProblemOptions"), std::string::npos);
}

// r = (x - target) / 1.
struct Prior {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - T(target);
    return true;
  }
  double target;
};

// The analytic line problem of the tests below: a prior x1 -> x1_target,
// the directed step x2 - x1 - 1 (source x1) and a prior x2 -> 0.
void AddLineProblem(DirectedSolver* solver,
                    double x1_target,
                    double* x1,
                    double* x2,
                    ceres::Problem* problem) {
  problem->AddResidualBlock(
      new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior{x1_target}),
      nullptr,
      x1);
  problem->AddResidualBlock(
      solver->MakeDirected(
          new ceres::AutoDiffCostFunction<Step, 1, 1, 1>(new Step), {0}),
      nullptr,
      x1,
      x2);
  problem->AddResidualBlock(
      new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior{0.0}),
      nullptr,
      x2);
}

// Analytic: estimate x1 (prior 2), plan x2 with a directed step x2 - x1 - 1
// and a prior x2 -> 0, so x2*(x1) = (x1 + 1) / 2. One round plans for the
// frozen initial x1 = 0 (x2 = 0.5); rounds to convergence plan for the
// estimate x1 = 2 (x2 = 1.5).
TEST(DirectedSolverTest, RoundsPlanForTheFrozenThenTheConvergedEstimate) {
  // -1: the constructor's 5 rounds, overridden per call to 1.
  for (const int max_rounds : {1, 5, -1}) {
    DirectedSolver solver(DirectedPolicy::kFrozenPerSolve,
                          max_rounds < 0 ? 5 : max_rounds);
    double x1 = 0.0, x2 = 0.0;
    ceres::Problem problem(solver.ProblemOptions());
    AddLineProblem(&solver, 2.0, &x1, &x2, &problem);
    const SolveReport report =
        max_rounds < 0 ? solver.Solve(TightSolverOptions(), &problem, 1)
                       : solver.Solve(TightSolverOptions(), &problem);
    ASSERT_TRUE(report.usable()) << report.message;
    EXPECT_NEAR(x1, 2.0, 1e-7);  // LM's function-tolerance limit here
    if (max_rounds != 5) {
      EXPECT_EQ(report.rounds, 1);
      EXPECT_NEAR(x2, 0.5, 1e-7);
    } else {
      EXPECT_GE(report.rounds, 2);
      EXPECT_NEAR(x2, 1.5, 1e-7);
    }
    EXPECT_EQ(report.unsuccessful_steps, 0);
    EXPECT_FALSE(solver.snapshot().engaged());  // live values after Solve
  }
}

// The reported costs are the true objective (Problem::Evaluate with live
// sources) before and after the solve, whether taken from Ceres' summary or
// evaluated, for every policy, with default and tight tolerances.
TEST(DirectedSolverTest, ReportedCostsAreTheTrueCosts) {
  const DirectedPolicy policies[] = {DirectedPolicy::kPlainLM,
                                     DirectedPolicy::kNonmonotonic,
                                     DirectedPolicy::kFrozenAtLinearisation,
                                     DirectedPolicy::kFrozenPerSolve};
  for (const ToyGraph& graph : {MakeLineToyGraph(), MakePoseChainToyGraph()}) {
    for (const DirectedPolicy policy : policies) {
      for (const bool tight : {false, true}) {
        ToyInstance instance(graph, Flow::kDirected, policy);
        double initial = 0.0, final_cost = 0.0;
        ASSERT_TRUE(
            instance.problem().Evaluate(ceres::Problem::EvaluateOptions(),
                                        &initial,
                                        nullptr,
                                        nullptr,
                                        nullptr));
        ceres::Solver::Options options =
            tight ? TightSolverOptions() : ceres::Solver::Options();
        const SolveReport report = instance.Solve(options);
        ASSERT_TRUE(report.usable()) << report.message;
        ASSERT_TRUE(
            instance.problem().Evaluate(ceres::Problem::EvaluateOptions(),
                                        &final_cost,
                                        nullptr,
                                        nullptr,
                                        nullptr));
        const std::string what = graph.name() + " " +
                                 DirectedPolicyName(policy) +
                                 (tight ? " tight" : " default");
        EXPECT_NEAR(report.initial_cost, initial, 1e-12 * (1.0 + initial))
            << what;
        EXPECT_NEAR(report.final_cost, final_cost, 1e-12 * (1.0 + final_cost))
            << what;
        EXPECT_LE(report.true_cost_evaluations, 2) << what;
      }
    }
  }
}

// A stage whose sources are constant blocks (each stage of the pipeline's
// module sweep): one kFrozenPerSolve round, both costs from Ceres' summary
// and no Problem::Evaluate; with set_evaluate_true_costs the same costs from
// two evaluations.
TEST(DirectedSolverTest, ConstantSourcesNeedNoCostEvaluation) {
  for (const bool evaluate : {false, true}) {
    DirectedSolver solver;
    solver.set_evaluate_true_costs(evaluate);
    double x1 = 2.0, x2 = 0.0;
    ceres::Problem problem(solver.ProblemOptions());
    AddLineProblem(&solver, 1.0, &x1, &x2, &problem);
    problem.SetParameterBlockConstant(&x1);
    const SolveReport report = solver.Solve(TightSolverOptions(), &problem, 1);
    ASSERT_TRUE(report.usable()) << report.message;
    EXPECT_EQ(report.true_cost_evaluations, evaluate ? 2 : 0);
    // cost = 0.5 ((x1 - 1)^2 + (x2 - x1 - 1)^2 + x2^2), x2 -> 1.5.
    EXPECT_NEAR(report.initial_cost, 0.5 * (1.0 + 9.0), 1e-12);
    EXPECT_NEAR(report.final_cost, 0.5 * (1.0 + 2.25 + 2.25), 1e-9);
    EXPECT_NEAR(x2, 1.5, 1e-7);
  }
}

// One kFrozenPerSolve round with a variable source: Ceres' final cost read
// the frozen x1 = 0 in the directed factor; the report corrects it by
// re-evaluating that one residual block (no Problem::Evaluate).
TEST(DirectedSolverTest, MovedSourcesCorrectCeresFinalCost) {
  DirectedSolver solver;
  double x1 = 0.0, x2 = 0.0;
  ceres::Problem problem(solver.ProblemOptions());
  AddLineProblem(&solver, 2.0, &x1, &x2, &problem);
  const SolveReport report = solver.Solve(TightSolverOptions(), &problem, 1);
  ASSERT_TRUE(report.usable()) << report.message;
  EXPECT_EQ(report.true_cost_evaluations, 0);
  EXPECT_EQ(report.reevaluated_residual_blocks, 1);
  double cost = 0.0;
  ASSERT_TRUE(problem.Evaluate(
      ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr));
  // x1 -> 2, x2 -> 0.5 (planned for the frozen x1 = 0): the true cost reads
  // the live x1, 0.5 ((0.5 - 2 - 1)^2 + 0.5^2) = 3.25.
  EXPECT_NEAR(cost, 3.25, 1e-6);
  EXPECT_NEAR(report.final_cost, cost, 1e-12);
  EXPECT_NEAR(report.initial_cost, 0.5 * (4.0 + 1.0), 1e-12);
}

// A stage with nothing variable (Ceres returns before iterating and leaves
// its step counts at -1): the report counts zero steps, not negative ones.
TEST(DirectedSolverTest, NothingVariableCountsNoSteps) {
  DirectedSolver solver;
  double x = 1.0;
  ceres::Problem problem(solver.ProblemOptions());
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior{2.0}),
      nullptr,
      &x);
  problem.SetParameterBlockConstant(&x);
  const SolveReport report = solver.Solve(TightSolverOptions(), &problem);
  EXPECT_TRUE(report.usable()) << report.message;
  EXPECT_EQ(report.successful_steps, 0);
  EXPECT_EQ(report.unsuccessful_steps, 0);
  EXPECT_EQ(report.iterations, 0);
  EXPECT_EQ(x, 1.0);
  EXPECT_EQ(report.initial_cost, 0.5);  // Ceres' fixed cost
  EXPECT_EQ(report.final_cost, 0.5);
}

// r = b - a - d.
struct Gap {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0] - T(d);
    return true;
  }
  double d;
};

// A window with an estimation chain x_i and a plan p_i: directed factors
// from x_7 (source) to each p_i (Cauchy loss), a chain over the p_i, and a
// directed factor inside the estimation chain, outside the plan's stage.
struct PlanWindow {
  PlanWindow() {
    const auto gap = [this](double d, std::vector<int> sources) {
      ceres::CostFunction* cost =
          new ceres::AutoDiffCostFunction<Gap, 1, 1, 1>(new Gap{d});
      return sources.empty() ? cost
                             : solver.MakeDirected(cost, std::move(sources));
    };
    for (int i = 0; i < 8; ++i) {
      const double init = 0.9 * i;
      window.AddBlock(Key{'x', i, 0}, Module::kEstimation, i, 1, &init);
      if (i > 0) {
        window.AddFactor(
            Module::kEstimation,
            gap(1.0, i == 1 ? std::vector<int>{0} : std::vector<int>{}),
            nullptr,
            std::vector<Key>{Key{'x', i - 1, 0}, Key{'x', i, 0}});
      }
    }
    const double zero = 0.0;
    for (int i = 0; i < 6; ++i) {
      const Key p{'p', i, 0};
      window.AddBlock(p, Module::kPlanning, 8, 1, &zero);
      plan.push_back(p);
      window.AddFactor(Module::kPlanning,
                       gap(0.5 * i + 0.3, {0}),
                       new ceres::CauchyLoss(1.0),
                       std::vector<Key>{Key{'x', 7, 0}, p});
      if (i > 0) {
        window.AddFactor(Module::kPlanning,
                         gap(0.4, {}),
                         nullptr,
                         std::vector<Key>{Key{'p', i - 1, 0}, p});
      }
    }
  }
  DirectedSolver::Minimizer Minimizer() {
    return [this](const ceres::Solver::Options& o,
                  ceres::Problem*,
                  ceres::Solver::Summary* summary) {
      SchurLmSolve(o, &window, plan, summary, /*fixed_factors=*/false);
    };
  }
  DirectedSolver solver;
  Window window;
  std::vector<Key> plan;
};

// A window stage solved by a minimiser over the window's stage residual
// blocks (Solve with `residuals`, the pipeline's downstream stages) is the
// solve on the stage's sub-problem (Window::SubProblem): the same plan bit
// for bit and the same report, also with the true costs evaluated (summed
// over the listed blocks, against Problem::Evaluate of the sub-problem).
// Without a minimiser such a solve is refused.
TEST(DirectedSolverTest, StageResidualsSolveAsTheSubProblem) {
  ceres::Solver::Options options = TightSolverOptions();
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  for (const bool evaluate : {false, true}) {
    SCOPED_TRACE(evaluate);
    PlanWindow listed, sub;
    listed.solver.set_evaluate_true_costs(evaluate);
    sub.solver.set_evaluate_true_costs(evaluate);
    const std::vector<ceres::ResidualBlockId> residuals =
        listed.window.StageResiduals(listed.plan);
    ASSERT_EQ(residuals.size(), 11u);
    const SolveReport a = listed.solver.Solve(
        options, &listed.window.problem(), 1, listed.Minimizer(), &residuals);
    const std::unique_ptr<ceres::Problem> problem =
        sub.window.SubProblem(sub.plan);
    const SolveReport b =
        sub.solver.Solve(options, problem.get(), 1, sub.Minimizer());
    ASSERT_TRUE(a.usable()) << a.message;
    ASSERT_TRUE(b.usable()) << b.message;
    EXPECT_GT(a.iterations, 2);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.true_cost_evaluations, evaluate ? 2 : 0);
    EXPECT_EQ(a.true_cost_evaluations, b.true_cost_evaluations);
    EXPECT_NEAR(a.initial_cost, b.initial_cost, 1e-14 * b.initial_cost);
    EXPECT_NEAR(a.final_cost, b.final_cost, 1e-14 * b.initial_cost);
    EXPECT_LT(a.final_cost, 0.5 * a.initial_cost);
    for (size_t i = 0; i < listed.plan.size(); ++i) {
      EXPECT_EQ(*listed.window.Data(listed.plan[i]),
                *sub.window.Data(sub.plan[i]))
          << i;
    }
    EXPECT_EQ(*listed.window.Data(Key{'x', 7, 0}), 0.9 * 7);
  }
  PlanWindow refused;
  const std::vector<ceres::ResidualBlockId> residuals =
      refused.window.StageResiduals(refused.plan);
  const SolveReport r = refused.solver.Solve(
      options, &refused.window.problem(), 1, nullptr, &residuals);
  EXPECT_FALSE(r.usable());
  EXPECT_NE(r.message.find("minimiser"), std::string::npos);
  EXPECT_EQ(*refused.window.Data(refused.plan[3]), 0.0);
}

// A solve on the whole window whose snapshot looks for its directed
// factors among Window::DirectedFactors() (bind_candidates, the pipeline's
// estimation stage) is the solve that walks every residual block: the same
// iterations, costs and blocks bit for bit. A candidate list missing one of
// them makes the solve fail (that factor's evaluation refuses to run
// unbound) instead of mixing live and frozen sources; candidates with
// `residuals` are refused.
TEST(DirectedSolverTest, BindCandidatesSolveAsTheWalk) {
  ceres::Solver::Options options = TightSolverOptions();
  options.linear_solver_type = ceres::DENSE_QR;
  PlanWindow listed, walked, short_list;
  const std::vector<ceres::ResidualBlockId> candidates =
      listed.window.DirectedFactors();
  ASSERT_EQ(candidates.size(), 7u);  // x0 -> x1 and x7 -> each p_i
  const SolveReport a = listed.solver.Solve(options,
                                            &listed.window.problem(),
                                            1,
                                            DirectedSolver::Minimizer(),
                                            nullptr,
                                            &candidates);
  const SolveReport b =
      walked.solver.Solve(options, &walked.window.problem(), 1);
  ASSERT_TRUE(a.usable()) << a.message;
  ASSERT_TRUE(b.usable()) << b.message;
  EXPECT_GT(a.iterations, 2);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.initial_cost, b.initial_cost);
  EXPECT_EQ(a.final_cost, b.final_cost);
  for (const Key& key : listed.window.Keys())
    EXPECT_EQ(*listed.window.Data(key), *walked.window.Data(key))
        << KeyToString(key);
  // The plan is for the frozen x7 (0.9 * 7), which the solve moved.
  EXPECT_NE(*listed.window.Data(Key{'x', 7, 0}), 0.9 * 7);

  std::vector<ceres::ResidualBlockId> missing =
      short_list.window.DirectedFactors();
  missing.erase(missing.begin() + 3);
  const SolveReport c = short_list.solver.Solve(options,
                                                &short_list.window.problem(),
                                                1,
                                                DirectedSolver::Minimizer(),
                                                nullptr,
                                                &missing);
  EXPECT_FALSE(c.usable());

  PlanWindow refused;
  const std::vector<ceres::ResidualBlockId> residuals =
      refused.window.StageResiduals(refused.plan);
  const std::vector<ceres::ResidualBlockId> all_directed =
      refused.window.DirectedFactors();
  const SolveReport r = refused.solver.Solve(options,
                                             &refused.window.problem(),
                                             1,
                                             refused.Minimizer(),
                                             &residuals,
                                             &all_directed);
  EXPECT_FALSE(r.usable());
  EXPECT_NE(r.message.find("bind_candidates"), std::string::npos);
  EXPECT_EQ(*refused.window.Data(refused.plan[3]), 0.0);
}

TEST(DirectedSolverTest, OptionsFollowThePolicy) {
  EXPECT_TRUE(DirectedSolver(DirectedPolicy::kNonmonotonic)
                  .SolverOptions()
                  .use_nonmonotonic_steps);
  EXPECT_FALSE(DirectedSolver().SolverOptions().use_nonmonotonic_steps);
  EXPECT_NE(DirectedSolver(DirectedPolicy::kFrozenAtLinearisation)
                .ProblemOptions()
                .evaluation_callback,
            nullptr);
  EXPECT_EQ(DirectedSolver(DirectedPolicy::kPlainLM)
                .ProblemOptions()
                .evaluation_callback,
            nullptr);
}

}  // namespace
}  // namespace dynojepp
