// How to solve a problem that contains directed factors (DESIGN.md §2, "Known
// pitfall: the trust-region merit function").
//
// Zeroing source Jacobians makes Ceres' linear model disagree with the true
// change of cost whenever a source block moves, so monotonic
// Levenberg-Marquardt rejects steps and can stop short. Four policies were
// measured (`dynojepp_toy --policy_report` prints the table; the problems are
// in dynojepp/toy/policy_problems.h; the reference is the sequential solve
// with tolerances 1e-15/1e-14/1e-14):
//
//   kPlainLM                Ceres defaults (monotonic LM on the true cost).
//   kNonmonotonic           use_nonmonotonic_steps = true.
//   kFrozenAtLinearisation  merit with the sources frozen at every
//                           linearisation point (SourceSnapshot as the
//                           Problem's EvaluationCallback).
//   kFrozenPerSolve         merit with the sources frozen for a whole
//                           ceres::Solve ("round"); re-frozen and re-solved
//                           until they stop moving (Ceres' parameter_tolerance
//                           test on the sources, at most max_rounds rounds).
//                           A round but the last ends early (IterationCallback)
//                           once the sources have settled away from their
//                           frozen values, and the next round starts from the
//                           previous trust-region radius.
//
// Measured with tight tolerances, Ceres 2.1 (rounds, iterations/rejected,
// est = max |estimate - estimation-only optimum|, plan = max |downstream -
// sequential solve|, grad = max |gradient of the downstream cost w.r.t. the
// downstream blocks with the estimate fixed| at the end):
//
//   1D toy shaped like DESIGN.md §2's (own numbers; initial grad 1.1e2)
//     plain LM                 1   24/6    est 2.3e-9  plan 1.7e-5  grad 5.4e-3
//     nonmonotonic             1    6/0    est 2.3e-9  plan 1.7e-5  grad 5.6e-3
//     frozen at linearisation  1   13/11   est 2.6e-5  plan 6.5e-2  grad 3.2e+1
//     frozen per solve         3    7/0    est 2e-14   plan 2.7e-9  grad 2.8e-7
//   SE(3) chain + planar plan (initial grad 2.5e2)
//     plain LM                 1   56/4    est 2.8e-10 plan 4.5e-9  grad 1.5e-7
//     nonmonotonic             1   51/0    est 2.8e-10 plan 8.0e-9  grad 1.3e-7
//     frozen at linearisation  1   54/4    est 2.8e-10 plan 3.4e-8  grad 2.8e-7
//     frozen per solve         5   93/17   est 2.8e-10 plan 1.5e-8  grad 2.1e-7
//   (the sequential solve itself: 10/3 estimation + 47/0 planning iterations;
//   iteration counts are Ceres', which counts iteration 0 once per solve)
//
// Why plain LM (and non-monotonic steps) stall on the 1D toy: once the
// estimate is within ~1e-9 of its optimum, each step still moves the source
// x1 by a fraction of that, and the directed motion factor's true cost
// changes by d f_plan / d x1 * dx1, which exceeds the model decrease the
// planning step earns; steps are rejected (or, non-monotonic, accepted
// without progress) and the solver ends 1.7e-5 short in the plan.
// Why the per-linearisation merit fails: Ceres 2.1's TrustRegionStepEvaluator
// keeps the accepted candidate's cost, computed with the *old* snapshot, as
// the reference for the next step; refreshing the snapshot shifts the cost by
// f_dir(s_old, t) - f_dir(s_new, t), so after a large source move every step
// is rejected (1D: 11 of 13) and it stops far from the fixed point.
//
// The library default is kFrozenPerSolve: within one ceres::Solve the
// objective Ceres sees is consistent with the zeroed Jacobians, so no step is
// rejected because of directedness, and its fixed point is exactly the
// acceptance criterion (estimate = estimation-only optimum, downstream
// first-order optimal given it). It is the only policy that reached the fixed
// point on the 1D toy. Its price is the extra rounds: from a cold start the
// first round plans against the initial sources (SE(3) chain: 93 iterations
// against plain LM's 56). In a receding-horizon loop the sources start at the
// previous window's estimate, so later rounds are short; max_rounds = 1
// gives the plan for the frozen (previous) estimate with no extra solve.
//
// Use:
//   DirectedSolver solver;                       // must outlive `problem`
//   ceres::Problem problem(solver.ProblemOptions());
//   problem.AddResidualBlock(
//       solver.MakeDirected(cost, {0}), nullptr, x_k, x_kp1);
//   SolveReport report = solver.Solve(solver.SolverOptions(), &problem);
// Factors made with the plain MakeDirected(cost, sources) are directed but not
// bound to the snapshot: under the frozen policies they read live sources
// (that is kPlainLM behaviour for those factors).
#ifndef DYNOJEPP_GRAPH_DIRECTED_SOLVER_H_
#define DYNOJEPP_GRAPH_DIRECTED_SOLVER_H_

#include <functional>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres/solver.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "dynojepp/graph/source_snapshot.h"

namespace dynojepp {

enum class DirectedPolicy {
  kPlainLM = 0,
  kNonmonotonic = 1,
  kFrozenAtLinearisation = 2,
  kFrozenPerSolve = 3,
};

constexpr DirectedPolicy kDefaultDirectedPolicy =
    DirectedPolicy::kFrozenPerSolve;

const char* DirectedPolicyName(DirectedPolicy policy);

// What a solve did. Costs are of the true objective (directed factors reading
// live sources), so they are comparable across policies: taken from Ceres'
// summary where it computed that number (the initial cost but under
// kFrozenAtLinearisation; the final cost of monotonic kPlainLM and
// kFrozenPerSolve solves, for the latter plus the change of the bound
// factors whose frozen sources moved in the last round, re-evaluated one by
// one), else recomputed with Problem::Evaluate. Equal to round-off either
// way (test/graph/directed_solver_test.cc).
struct SolveReport {
  DirectedPolicy policy = kDefaultDirectedPolicy;
  int rounds = 0;      // ceres::Solve calls (kFrozenPerSolve re-solves)
  int iterations = 0;  // successful + unsuccessful steps, over all rounds
  int successful_steps = 0;
  int unsuccessful_steps = 0;  // rejected steps
  ceres::TerminationType termination = ceres::FAILURE;
  std::string message;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  // Problem::Evaluate calls made for the two costs (0, 1 or 2), and the
  // residual blocks evaluated instead to correct Ceres' final cost for
  // moved frozen sources.
  int true_cost_evaluations = 0;
  int reevaluated_residual_blocks = 0;
  double time_seconds = 0.0;
  // Ceres' own time breakdown, summed over the rounds (Solver::Summary):
  // preprocessing (program reduction, ordering, symbolic analysis), residual
  // and Jacobian evaluation, and the linear solver (Schur complement and
  // factorisation).
  double preprocessor_seconds = 0.0;
  double residual_seconds = 0.0;
  double jacobian_seconds = 0.0;
  double linear_solver_seconds = 0.0;
  // Linear-solver iterations summed over Ceres' iterations and the rounds
  // (IterationSummary::linear_solver_iterations: CG steps for the iterative
  // solvers, 1 for the direct ones).
  int linear_solver_iterations = 0;

  // CONVERGENCE or NO_CONVERGENCE (iteration limit): the parameter blocks hold
  // the solver's last accepted iterate.
  bool usable() const {
    return termination == ceres::CONVERGENCE ||
           termination == ceres::NO_CONVERGENCE ||
           termination == ceres::USER_SUCCESS;
  }
  std::string BriefReport() const;
};

class DirectedSolver {
 public:
  // max_rounds bounds the re-solves of kFrozenPerSolve.
  explicit DirectedSolver(DirectedPolicy policy = kDefaultDirectedPolicy,
                          int max_rounds = 5);
  DirectedSolver(const DirectedSolver&) = delete;
  DirectedSolver& operator=(const DirectedSolver&) = delete;

  DirectedPolicy policy() const { return policy_; }

  // true: evaluate both costs with Problem::Evaluate in every Solve (the
  // behaviour before issue #8; a reference for tests and the bench's
  // "truecost" ablation). Default false (see SolveReport).
  void set_evaluate_true_costs(bool evaluate) {
    evaluate_true_costs_ = evaluate;
  }
  bool evaluate_true_costs() const { return evaluate_true_costs_; }

  // `base` with the evaluation callback the policy needs. The Problem must be
  // constructed with these options and must not outlive this object.
  ceres::Problem::Options ProblemOptions(
      ceres::Problem::Options base = ceres::Problem::Options()) const;

  // Recommended solver options for the policy: Ceres defaults (LM, the
  // default tolerances, which callers tighten for reference solves) plus
  // use_nonmonotonic_steps for kNonmonotonic.
  ceres::Solver::Options SolverOptions() const;

  // A directed factor (sources = indices into inner's parameter blocks),
  // bound to this solver's snapshot under the frozen-source policies.
  ceres::CostFunction* MakeDirected(ceres::CostFunction* inner,
                                    std::vector<int> source_blocks) const;

  // Solves `problem` (built with ProblemOptions()). Fails with a message,
  // without touching the parameters, when the policy needs the callback and
  // the problem was built without it, or the options enable inner iterations.
  SolveReport Solve(const ceres::Solver::Options& options,
                    ceres::Problem* problem);
  // As Solve, with at most `max_rounds` (>= 1) kFrozenPerSolve rounds
  // instead of the constructor's (1: one ceres::Solve with the sources
  // frozen at their values on entry, e.g. a stage whose sources are
  // constant blocks).
  SolveReport Solve(const ceres::Solver::Options& options,
                    ceres::Problem* problem,
                    int max_rounds);
  // What a round runs in place of ceres::Solve: the same contract (the
  // problem's blocks hold the result, the summary filled as Ceres fills the
  // fields read here), e.g. SchurLmSolve (graph/schur_lm.h) on a window
  // stage. Not with kFrozenAtLinearisation, whose snapshot is Ceres'
  // evaluation callback (a failed report otherwise).
  using Minimizer = std::function<void(
      const ceres::Solver::Options&, ceres::Problem*, ceres::Solver::Summary*)>;
  SolveReport Solve(const ceres::Solver::Options& options,
                    ceres::Problem* problem,
                    int max_rounds,
                    const Minimizer& minimizer);
  // As above, with the objective the residual blocks `residuals` of
  // `problem` alone (nullptr: all of them): the minimiser solves over them
  // (e.g. SchurLmSolve on a window stage without the factors touching no
  // stage block), the snapshot binds only their directed factors and the
  // true costs sum only theirs. The same solve as on a sub-problem of just
  // those residual blocks in that order (Window::SubProblem), without
  // building it. Needs a minimiser (ceres::Solve would solve all of
  // `problem`; a failed report otherwise).
  //
  // bind_candidates (with residuals == nullptr; nullptr: all of problem's
  // residual blocks): the residual blocks the snapshot looks for its
  // directed factors in, instead of every residual block of `problem`. They
  // must hold every residual block of `problem` whose cost is a
  // DirectedCostFunction of this solver, in the problem's program order
  // (Window::DirectedFactors() on a window's problem): then the binding, and
  // so the solve, is the same as without, for a pass over a few factors
  // instead of all of them (issue #8: the estimation stage walked the whole
  // window's ~8000). A directed factor left out is not bound, and its
  // evaluation fails (DirectedCostFunction refuses to mix frozen and live
  // sources), so the solve does. Refused together with `residuals`.
  SolveReport Solve(
      const ceres::Solver::Options& options,
      ceres::Problem* problem,
      int max_rounds,
      const Minimizer& minimizer,
      const std::vector<ceres::ResidualBlockId>* residuals,
      const std::vector<ceres::ResidualBlockId>* bind_candidates = nullptr);

  const SourceSnapshot& snapshot() const { return snapshot_; }

 private:
  bool UsesSnapshot() const;

  DirectedPolicy policy_;
  int max_rounds_;
  bool evaluate_true_costs_ = false;
  SourceSnapshot snapshot_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_DIRECTED_SOLVER_H_
