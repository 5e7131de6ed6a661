#include "dynojepp/graph/directed_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "ceres/iteration_callback.h"

namespace dynojepp {
namespace {

// The true cost at the current parameter values; false if evaluation fails.
bool TrueCost(ceres::Problem* problem, double* cost) {
  ceres::Problem::EvaluateOptions options;
  return problem->Evaluate(options, cost, nullptr, nullptr, nullptr);
}

// The summed cost (loss applied) of `ids` at the current parameter values.
bool SumCosts(const ceres::Problem& problem,
              const std::vector<ceres::ResidualBlockId>& ids,
              double* cost) {
  *cost = 0.0;
  for (ceres::ResidualBlockId id : ids) {
    double c = 0.0;
    if (!problem.EvaluateResidualBlock(id, true, &c, nullptr, nullptr))
      return false;
    *cost += c;
  }
  return true;
}

// Ends a frozen-per-solve round early once the sources have settled away
// from their frozen values: planning further against stale sources is wasted
// work. "Settled": the last accepted step moved them by less than
// kSettledFraction of their displacement from the frozen copy. Needs
// update_state_every_iteration so that the user's blocks hold the iterate.
class SourcesSettledCallback final : public ceres::IterationCallback {
 public:
  static constexpr double kSettledFraction = 1e-3;

  SourcesSettledCallback(const SourceSnapshot* snapshot, double tolerance)
      : snapshot_(snapshot), tolerance_(tolerance) {
    snapshot_->CopyLive(&previous_);
  }

  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || !summary.step_is_successful) {
      return ceres::SOLVER_CONTINUE;
    }
    snapshot_->CopyLive(&current_);
    double step = 0.0;
    for (size_t i = 0; i < current_.size(); ++i) {
      step = std::max(step, std::abs(current_[i] - previous_[i]));
    }
    previous_.swap(current_);
    const double displacement = snapshot_->MaxDisplacement();
    if (displacement > tolerance_ && step <= kSettledFraction * displacement) {
      terminated_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

  bool terminated() const { return terminated_; }

 private:
  const SourceSnapshot* snapshot_;
  double tolerance_;
  bool terminated_ = false;
  std::vector<double> previous_;
  std::vector<double> current_;
};

}  // namespace

const char* DirectedPolicyName(DirectedPolicy policy) {
  switch (policy) {
    case DirectedPolicy::kPlainLM:
      return "plain_lm";
    case DirectedPolicy::kNonmonotonic:
      return "nonmonotonic";
    case DirectedPolicy::kFrozenAtLinearisation:
      return "frozen_at_linearisation";
    case DirectedPolicy::kFrozenPerSolve:
      return "frozen_per_solve";
  }
  return "unknown";
}

std::string SolveReport::BriefReport() const {
  char buffer[256];
  std::snprintf(
      buffer,
      sizeof(buffer),
      "%s: %d round(s), %d iterations (%d accepted, %d rejected), %s, "
      "cost %.6e -> %.6e, %.3f ms",
      DirectedPolicyName(policy),
      rounds,
      iterations,
      successful_steps,
      unsuccessful_steps,
      ceres::TerminationTypeToString(termination),
      initial_cost,
      final_cost,
      1e3 * time_seconds);
  return buffer;
}

DirectedSolver::DirectedSolver(DirectedPolicy policy, int max_rounds)
    : policy_(policy), max_rounds_(max_rounds < 1 ? 1 : max_rounds) {
  snapshot_.set_refresh_at_linearisation(
      policy == DirectedPolicy::kFrozenAtLinearisation);
}

bool DirectedSolver::UsesSnapshot() const {
  return policy_ == DirectedPolicy::kFrozenAtLinearisation ||
         policy_ == DirectedPolicy::kFrozenPerSolve;
}

ceres::Problem::Options DirectedSolver::ProblemOptions(
    ceres::Problem::Options base) const {
  if (policy_ == DirectedPolicy::kFrozenAtLinearisation) {
    // The snapshot is only read, never written, by the evaluations; the
    // const_cast is the price of Ceres' non-const callback pointer.
    base.evaluation_callback = const_cast<SourceSnapshot*>(&snapshot_);
  }
  return base;
}

ceres::Solver::Options DirectedSolver::SolverOptions() const {
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.use_nonmonotonic_steps = policy_ == DirectedPolicy::kNonmonotonic;
  return options;
}

ceres::CostFunction* DirectedSolver::MakeDirected(
    ceres::CostFunction* inner, std::vector<int> source_blocks) const {
  return dynojepp::MakeDirected(
      inner, std::move(source_blocks), UsesSnapshot() ? &snapshot_ : nullptr);
}

SolveReport DirectedSolver::Solve(const ceres::Solver::Options& options,
                                  ceres::Problem* problem) {
  return Solve(options, problem, max_rounds_);
}

SolveReport DirectedSolver::Solve(const ceres::Solver::Options& options,
                                  ceres::Problem* problem,
                                  int max_rounds) {
  return Solve(options, problem, max_rounds, Minimizer());
}

SolveReport DirectedSolver::Solve(const ceres::Solver::Options& options,
                                  ceres::Problem* problem,
                                  int max_rounds,
                                  const Minimizer& minimizer) {
  return Solve(options, problem, max_rounds, minimizer, nullptr);
}

SolveReport DirectedSolver::Solve(
    const ceres::Solver::Options& options,
    ceres::Problem* problem,
    int max_rounds,
    const Minimizer& minimizer,
    const std::vector<ceres::ResidualBlockId>* residuals,
    const std::vector<ceres::ResidualBlockId>* bind_candidates) {
  const auto start = std::chrono::steady_clock::now();
  SolveReport report;
  report.policy = policy_;
  if (residuals != nullptr && !minimizer) {
    report.message =
        "a solve over some of a problem's residual blocks needs a minimiser";
    return report;
  }
  if (residuals != nullptr && bind_candidates != nullptr) {
    report.message =
        "bind_candidates are for a solve over all of a problem's residual "
        "blocks (the listed residual blocks are the candidates)";
    return report;
  }
  // The objective's true cost: the whole problem's, or the listed blocks'.
  auto true_cost = [problem, residuals](double* cost) {
    return residuals != nullptr ? SumCosts(*problem, *residuals, cost)
                                : TrueCost(problem, cost);
  };
  const bool per_linearisation =
      policy_ == DirectedPolicy::kFrozenAtLinearisation;
  if (per_linearisation && minimizer) {
    report.message =
        "the frozen-at-linearisation policy needs ceres::Solve (its "
        "snapshot is Ceres' evaluation callback)";
    return report;
  }
  if (per_linearisation && options.use_inner_iterations) {
    report.message =
        "inner iterations are incompatible with the evaluation "
        "callback of the frozen-at-linearisation policy";
    return report;
  }
  // The true costs come from Ceres' own summary where that is the same
  // number (README "Performance"); the per-linearisation policy always
  // evaluates the initial cost, which also proves the callback is installed.
  const bool evaluate_initial = evaluate_true_costs_ || per_linearisation;
  if (evaluate_initial) {
    const int callbacks_before = snapshot_.num_callbacks();
    ++report.true_cost_evaluations;
    if (!true_cost(&report.initial_cost)) {
      report.message = "the initial cost could not be evaluated";
      return report;
    }
    if (per_linearisation && snapshot_.num_callbacks() == callbacks_before) {
      report.message =
          "the problem was not built with "
          "DirectedSolver::ProblemOptions() (no evaluation "
          "callback), so the frozen-at-linearisation policy cannot "
          "work";
      return report;
    }
  }

  ceres::Solver::Options solver_options = options;
  if (policy_ == DirectedPolicy::kNonmonotonic) {
    solver_options.use_nonmonotonic_steps = true;
  }
  // The residual blocks the snapshot binds among (nullptr: all of them).
  const std::vector<ceres::ResidualBlockId>* candidates =
      residuals != nullptr ? residuals : bind_candidates;
  if (UsesSnapshot() &&
      !(candidates != nullptr
            ? snapshot_.Engage(*problem, *candidates, &report.message)
            : snapshot_.Engage(*problem, &report.message))) {
    return report;
  }
  const bool per_solve = policy_ == DirectedPolicy::kFrozenPerSolve;
  const int rounds = per_solve ? std::max(1, max_rounds) : 1;
  const double tolerance_scale = solver_options.parameter_tolerance;
  double radius = solver_options.initial_trust_region_radius;
  bool have_initial = evaluate_initial;
  // Whether Ceres' final cost of the last round is the true final cost (see
  // the comment after the loop).
  bool ceres_final_is_true = false;
  double ceres_final = 0.0;
  // The bound residual blocks whose sources moved in the last round, and
  // their cost with the frozen sources (what Ceres' final cost contains).
  std::vector<ceres::ResidualBlockId> moved;
  double moved_frozen_cost = 0.0;
  for (int round = 0; round < rounds; ++round) {
    const double tolerance =
        tolerance_scale * (snapshot_.MaxAbsSource() + tolerance_scale);
    ceres::Solver::Options round_options = solver_options;
    // A later round continues where the previous one left the trust region
    // instead of re-learning it from the initial radius.
    round_options.initial_trust_region_radius = radius;
    std::unique_ptr<SourcesSettledCallback> settled;
    // Every round but the last ends early once the sources settle.
    if (per_solve && round + 1 < rounds) {
      settled = std::make_unique<SourcesSettledCallback>(&snapshot_, tolerance);
      round_options.update_state_every_iteration = true;
      round_options.callbacks.push_back(settled.get());
    }
    ceres::Solver::Summary summary;
    if (minimizer) {
      minimizer(round_options, problem, &summary);
    } else {
      ceres::Solve(round_options, problem, &summary);
    }
    ++report.rounds;
    // Ceres' initial cost (minimiser cost of the first iterate + the cost of
    // the residual blocks it removed as fixed) is the true cost on entry: the
    // sources are frozen at their live values and nothing has moved yet. -1
    // if Ceres did not get that far.
    if (!have_initial && summary.initial_cost >= 0.0) {
      report.initial_cost = summary.initial_cost;
      have_initial = true;
    }
    ceres_final = summary.final_cost;
    ceres_final_is_true = summary.final_cost >= 0.0 &&
                          !solver_options.use_nonmonotonic_steps &&
                          !per_linearisation;
    // Ceres leaves the counts at -1 when it returns before iterating (no
    // variable parameter block).
    report.successful_steps += std::max(0, summary.num_successful_steps);
    report.unsuccessful_steps += std::max(0, summary.num_unsuccessful_steps);
    report.termination = summary.termination_type;
    report.message = summary.message;
    report.preprocessor_seconds += summary.preprocessor_time_in_seconds;
    report.residual_seconds += summary.residual_evaluation_time_in_seconds;
    report.jacobian_seconds += summary.jacobian_evaluation_time_in_seconds;
    report.linear_solver_seconds += summary.linear_solver_time_in_seconds;
    for (const ceres::IterationSummary& it : summary.iterations)
      report.linear_solver_iterations += it.linear_solver_iterations;
    if (!summary.iterations.empty()) {
      radius = std::clamp(summary.iterations.back().trust_region_radius,
                          solver_options.min_trust_region_radius * 1e3,
                          solver_options.initial_trust_region_radius);
    }
    if (summary.termination_type == ceres::FAILURE ||
        (summary.termination_type == ceres::USER_FAILURE) || !per_solve) {
      break;
    }
    // Re-solve with the sources frozen at their new values until they stop
    // moving (Ceres' own step-size criterion, on the sources). In a directed
    // graph the upstream blocks do not depend on the downstream ones, so the
    // last round normally only moves the downstream blocks.
    const double change = snapshot_.MaxDisplacement();
    const bool last =
        round + 1 == rounds ||
        (change <= tolerance && !(settled && settled->terminated()));
    if (last) {
      // Frozen sources that moved in this round: Ceres' final cost read the
      // frozen values in the bound factors that have them. Their costs with
      // the frozen values now, and with the live ones after Disengage(),
      // correct it (cheaper than evaluating the whole problem).
      if (change != 0.0 && !evaluate_true_costs_) {
        moved = snapshot_.BoundBlocksWithMovedSources();
        if (!SumCosts(*problem, moved, &moved_frozen_cost)) {
          ceres_final_is_true = false;
        }
      }
      break;
    }
    snapshot_.Refreeze();
  }
  if (UsesSnapshot()) snapshot_.Disengage();
  if (!moved.empty() && ceres_final_is_true) {
    double live = 0.0;
    if (SumCosts(*problem, moved, &live)) {
      ceres_final += live - moved_frozen_cost;
      report.reevaluated_residual_blocks = static_cast<int>(moved.size());
    } else {
      ceres_final_is_true = false;
    }
  }

  report.iterations = report.successful_steps + report.unsuccessful_steps;
  if (!have_initial) {
    ++report.true_cost_evaluations;
    if (!true_cost(&report.initial_cost)) {
      report.message += " (the initial cost could not be evaluated)";
    }
  }
  // Ceres' final cost is the minimum cost over its iterations (for monotonic
  // LM: that of the iterate it returns) of the objective it saw. That is the
  // true objective (after the correction above for bound factors whose
  // frozen sources moved in the last kFrozenPerSolve round) unless steps
  // were non-monotonic or the sources were re-snapshotted at
  // linearisations. A FAILURE ends the loop before the correction, so it is
  // evaluated as well.
  if (!evaluate_true_costs_ && ceres_final_is_true &&
      report.termination != ceres::FAILURE &&
      report.termination != ceres::USER_FAILURE) {
    report.final_cost = ceres_final;
  } else {
    ++report.true_cost_evaluations;
    if (!true_cost(&report.final_cost)) {
      report.termination = ceres::FAILURE;
      report.message += " (the final cost could not be evaluated)";
    }
  }
  report.time_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return report;
}

}  // namespace dynojepp
