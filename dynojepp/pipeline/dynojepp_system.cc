#include "dynojepp/pipeline/dynojepp_system.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "dynojepp/estimation/keys.h"
#include "dynojepp/factors/dynamic_obstacle_factor.h"
#include "dynojepp/factors/limit_factor.h"
#include "dynojepp/factors/static_obstacle_factor.h"
#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/remaining_decrease.h"
#include "dynojepp/graph/schur_lm.h"
#include "dynojepp/graph/step_limit.h"

namespace dynojepp {
namespace {

// Keys of the planning blocks (module planning; rebuilt every step).
Key PlannedPoseKey(int i) { return Key{'p', i, 0}; }
Key PlannedVelocityKey(int i) { return Key{'v', i, 0}; }
Key PlannedAccelerationKey(int i) { return Key{'a', i, 0}; }
// The known v_k and a_{k-1}: constant blocks, tagged planning so that they
// leave with the horizon.
const Key kCurrentVelocityKey{'V', 0, 0};
const Key kPreviousAccelerationKey{'A', 0, 0};

bool AllFinite(const double* d, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(d[i])) return false;
  }
  return true;
}

// The braking roll-out from (pose, velocity): a = BrakingAcceleration
// until stopped, then standing; N poses x_{k+1..k+N}.
void BrakingRollOut(const MpcConfig& mpc,
                    const Eigen::Vector3d& pose,
                    const Eigen::Vector2d& velocity,
                    std::vector<Eigen::Vector3d>* poses,
                    std::vector<Eigen::Vector2d>* velocities,
                    std::vector<Eigen::Vector2d>* accelerations) {
  Eigen::Vector2d v = velocity;
  Eigen::Vector3d x = pose;
  for (int i = 0; i < mpc.horizon; ++i) {
    const Eigen::Vector2d a = BrakingAcceleration(mpc, v);
    v += a * mpc.dt;
    if (x.allFinite()) x = UnicyclePropagate(x, v, mpc.dt);
    poses->push_back(x);
    velocities->push_back(v);
    accelerations->push_back(a);
  }
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

const char* SolveStrategyName(SolveStrategy strategy) {
  switch (strategy) {
    case SolveStrategy::kModuleSweep:
      return "module_sweep";
    case SolveStrategy::kJointLM:
      return "joint_lm";
  }
  return "unknown";
}

DynoJeppConfig::DynoJeppConfig() {
  // Prediction needs object estimates that stay anchored once the object's
  // keyframe leaves the window. The estimator's default kMarginalizeTracks
  // keeps dynamic tracks in the Markov blanket (estimator.h), so it does:
  // replaying exp03_head_on it tracks the head-on object as well as the
  // exact kMarkovBlanket (max centre error 0.333 vs 0.331 m, window 10) at
  // ~1/9 of the cost; kDropObservations drifts there (5.8 m).
  estimator.point_marginalization = PointMarginalization::kMarginalizeTracks;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::SPARSE_SCHUR;
  solver.max_num_iterations = 30;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  // Ceres' absolute default (1e-10) sits at round-off level for a stage that
  // starts at its optimum (the prediction stage from the roll-out: gradient
  // ~5e-10), which then rejected ~15 steps until the trust region collapsed.
  solver.gradient_tolerance = 1e-8;
  // The estimation stage (issue #8, README "Performance"): conjugate
  // gradients on the implicit Schur complement. Per LM iteration it avoids
  // building, sorting and factoring the reduced system (SPARSE_SCHUR); same
  // number of LM iterations on the bench. Preconditioner: the block
  // diagonal of J^T J over the kept blocks (JACOBI) rather than of the
  // Schur complement (SCHUR_JACOBI, until session 7): with two LM
  // iterations per stage, building SCHUR_JACOBI's (an elimination pass over
  // every point per iteration) cost more than the ~2 CG iterations it saves
  // (linear solver 1.3-3.5 ms less per step in five interleaved pairs).
  // Only the iterative solvers read it.
  solver.preconditioner_type = ceres::JACOBI;
  // No Jacobi scaling of the Jacobian's columns (README "Performance",
  // session 10). Ceres' LM damps with diag(J^T J) of the Jacobian it solves
  // with, so a constant diagonal column scaling S (Ceres': 1 / (1 +
  // |column|), fixed per solve) changes neither the damped step (S^-1
  // diag(S J^T J S) S^-1 = diag(J^T J)) nor the CG iterates with a block
  // diagonal preconditioner: the same solver up to round-off and the
  // 1e-6 clamp on the damping diagonal. Scaling cost one pass over the
  // Jacobian per evaluation, 3.5 % of the step's instructions on the bench.
  // The closed loop (100 runs) came out the same: round-off grows into
  // different runs there, but the median per-run ratios of ME_t, ME_r and
  // ATE are 1.000, 17 runs have the same ME_t to the last printed digit, 95
  // succeed (94).
  solver.jacobi_scaling = false;
  estimation_stage.linear_solver = ceres::ITERATIVE_SCHUR;
  // Stop the estimation stage once what is left to gain is noise (README
  // "Performance", session 7): with Ceres' relative 1e-6 alone its last LM
  // iteration gained ~0.005 of a cost of ~3000 and was the dearest one.
  estimation_stage.remaining_decrease_tolerance = 0.01;
  // At most 20 CG iterations per LM iteration of the estimation stage
  // (README "Performance", session 8): a typical LM iteration needs ~7; on
  // the bench the hardest solves took up to 98 over three LM iterations
  // (p99 78, each ~0.3 ms) and were the slowest steps; capped: max 46, p99
  // 36, the same LM iteration count in every step.
  estimation_stage.max_linear_solver_iterations = 20;
  // Not set here (README "Performance", session 9): the estimation stage's
  // max_successful_steps, an initial_trust_region_radius of 1e8 (a
  // Gauss-Newton first step) and object_refinement_steps. Ceres starts every
  // solve at its initial radius (1e4: damping 1e-4 diag(J^T J)), which holds
  // back the weakly observed directions (the motion of an object seen with
  // 3-6 points): one exp04 route-replay frame took 6 LM steps (670 -> 602
  // -> 588 -> 584 -> 583.5), from 1e8 one (670 -> 582.4). One or two steps
  // per frame from 1e8 cut the step's instructions by 4-32 % on the bench,
  // but each variant cost accuracy or robustness somewhere: one step grew
  // the closed-loop object motion errors ~40 %; one step + 2 object steps
  // (-12 %) and two steps (-4 %) recovered from a 1 m odometry spike a frame
  // or two later than the unlimited stage (test/eval's fault loop); 1e8
  // alone had one closed-loop run at 11.7 deg ME_r in 100.
}

DynoJeppSystem::DynoJeppSystem(const DynoJeppConfig& config, const Esdf* esdf)
    : config_(config),
      esdf_(esdf),
      solver_(config.policy, config.max_rounds),
      estimator_(config.estimator),
      global_planner_(esdf, config.global_planner),
      horizon_(config.mpc.horizon),
      previous_plan_(config.mpc.horizon),
      track_gate_(config.track_gate) {
  solver_.set_evaluate_true_costs(config.evaluate_true_costs);
  if (esdf == nullptr) {
    throw std::invalid_argument("DynoJeppSystem: the Esdf must not be null");
  }
  const Status s = Estimator::ValidateOptions(config.estimator);
  if (!s.ok()) {
    throw std::invalid_argument("DynoJeppSystem: estimator options: " +
                                s.message());
  }
  for (const DynoJeppConfig::StageOptions* o : {&config.estimation_stage,
                                                &config.prediction_stage,
                                                &config.planning_stage}) {
    if (!(o->remaining_decrease_tolerance >= 0.0) ||
        !std::isfinite(o->remaining_decrease_tolerance)) {
      throw std::invalid_argument(
          "DynoJeppSystem: StageOptions::remaining_decrease_tolerance must be "
          "finite and >= 0");
    }
    if (o->max_linear_solver_iterations < 0) {
      throw std::invalid_argument(
          "DynoJeppSystem: StageOptions::max_linear_solver_iterations must be "
          ">= 0");
    }
    if (o->max_successful_steps < 0) {
      throw std::invalid_argument(
          "DynoJeppSystem: StageOptions::max_successful_steps must be >= 0");
    }
    if (!(o->initial_trust_region_radius >= 0.0) ||
        !std::isfinite(o->initial_trust_region_radius)) {
      throw std::invalid_argument(
          "DynoJeppSystem: StageOptions::initial_trust_region_radius must be "
          "finite and >= 0");
    }
  }
  if (config.object_refinement_steps < 0) {
    throw std::invalid_argument(
        "DynoJeppSystem: object_refinement_steps must be >= 0");
  }
  if (config.mpc.horizon < 1 || !(config.mpc.dt > 0.0)) {
    throw std::invalid_argument("DynoJeppSystem: horizon >= 1 and dt > 0");
  }
  if (config_.prediction_uses_estimator_smoothing) {
    config_.prediction.smoothing_covariance =
        config.estimator.smoothing_covariance;
  }
}

Status DynoJeppSystem::SetGoal(const Eigen::Vector2d& start,
                               const Eigen::Vector3d& goal) {
  has_goal_ = false;
  progress_ = 0.0;
  goal_ = goal;
  if (!goal.allFinite()) {
    // The planner checks x, y; the heading is only used near the goal.
    goal_error_ = "goal: not finite";
    return Status::Error(goal_error_);
  }
  const GlobalPlanResult plan = global_planner_.Plan(start, goal.head<2>());
  if (!plan.ok) {
    goal_error_ = "no global path: " + plan.message;
    return Status::Error(goal_error_);
  }
  path_ = ResamplePath(plan.path, config_.global_path_spacing);
  has_goal_ = true;
  return Status::Ok();
}

StepResult DynoJeppSystem::Brake(StepResult result,
                                 const Eigen::Vector3d& pose,
                                 const Eigen::Vector2d& velocity,
                                 const std::string& reason) {
  const MpcConfig& mpc = config_.mpc;
  result.ok = false;
  result.reason = reason;
  has_previous_plan_ = false;
  result.plan_poses.clear();
  result.plan_velocities.clear();
  result.plan_accelerations.clear();
  if (!velocity.allFinite()) {
    result.acceleration.setZero();
    result.velocity.setZero();
    previous_acceleration_.setZero();
    return result;
  }
  BrakingRollOut(mpc,
                 pose,
                 velocity,
                 &result.plan_poses,
                 &result.plan_velocities,
                 &result.plan_accelerations);
  result.acceleration = result.plan_accelerations.front();
  result.velocity = result.plan_velocities.front();
  if (pose.allFinite()) {
    result.min_plan_clearance = MinClearanceAlong(
        *esdf_, pose, result.plan_poses, esdf_->resolution() / 2);
  }
  previous_acceleration_ = result.acceleration;
  return result;
}

std::vector<PredictionAnchor> DynoJeppSystem::FindAnchors(
    int64_t k, const StepInput& input) {
  std::vector<PredictionAnchor> anchors;
  Window& window = estimator_.window();
  const std::vector<int64_t>& frames = estimator_.Frames();
  for (int64_t object : estimator_.Objects()) {
    const std::vector<int64_t>& seen = estimator_.ObjectFrames(object);
    // The anchor is the newest sighting f = seen[i] whose previous sighting
    // is the frame fed just before f, in the same keyframe, seen at most
    // max_unseen_seconds ago: usually the last sighting. An object that
    // reappears after a gap (a sensor dropout, an occlusion) starts a new
    // keyframe with a single sighting; until it has two, it is predicted
    // from the last pair before the gap instead of not at all (the plan of
    // that one frame ignored it and the swerve that followed was wider).
    const auto try_anchor = [&](size_t i) {
      const int64_t f = seen[i];
      // The frame fed just before f must hold the other motion estimate.
      auto it = std::lower_bound(frames.begin(), frames.end(), f);
      if (it == frames.begin() || it == frames.end() || *it != f) return false;
      const int64_t prev = *(it - 1);
      if (seen[i - 1] != prev) return false;
      const Result<SE3d> H_f = estimator_.Motion(object, f);
      const Result<SE3d> H_p = estimator_.Motion(object, prev);
      const Result<SE3d> L_f = estimator_.ObjectPose(object, f);
      const Result<SE3d> L_p = estimator_.ObjectPose(object, prev);
      if (!H_f.ok() || !H_p.ok() || !L_f.ok() || !L_p.ok()) return false;
      const SE3d L_e = H_f.value().inverse() * L_f.value();
      const SE3d L_e_prev = H_p.value().inverse() * L_p.value();
      // Both in one keyframe (a reappearing object starts a new one).
      if ((L_e.translation() - L_e_prev.translation()).norm() > 1e-6)
        return false;

      PredictionAnchor anchor;
      anchor.object = object;
      anchor.last_frame = f;
      auto radius = input.object_radii.find(object);
      anchor.radius = radius != input.object_radii.end()
                          ? radius->second
                          : config_.default_object_radius;
      // Prediction and planning work at the object's centre: the embedded
      // frame moved to the estimator's centre fit (L_e itself is on the near
      // surface, ~ a radius short). H_t L_c is then the centre-anchored pose
      // for the estimated and the predicted motions alike. If the fit is not
      // available (or of another keyframe, e.g. the pair before a gap), L_e.
      const Result<ObjectCentreInBody> centre =
          estimator_.ObjectCentre(object, anchor.radius);
      anchor.L_e =
          centre.ok() &&
                  (centre->L_e.translation() - L_e.translation()).norm() <= 1e-6
              ? SE3d(Eigen::Quaterniond::Identity(), centre->L_c.translation())
              : SE3d(Eigen::Quaterniond::Identity(), L_e.translation());
      if (window.Has(MotionKey(object, f)) &&
          window.Has(MotionKey(object, prev))) {
        anchor.H_prev = window.Data(MotionKey(object, prev));
        anchor.H_last = window.Data(MotionKey(object, f));
      } else {
        // Left the window: constant copies of the stored estimates.
        double buffer[kPoseSize];
        H_p.value().ToArray(buffer);
        anchor.H_prev = window.AddBlock(AnchorMotionKey(object, prev),
                                        Module::kPrediction,
                                        prev,
                                        kPoseSize,
                                        buffer,
                                        SharedSE3Manifold());
        H_f.value().ToArray(buffer);
        anchor.H_last = window.AddBlock(AnchorMotionKey(object, f),
                                        Module::kPrediction,
                                        f,
                                        kPoseSize,
                                        buffer,
                                        SharedSE3Manifold());
        if (anchor.H_prev == nullptr || anchor.H_last == nullptr) return false;
        window.SetConstant(AnchorMotionKey(object, prev));
        window.SetConstant(AnchorMotionKey(object, f));
      }
      anchors.push_back(anchor);
      return true;
    };
    for (size_t i = seen.size(); i-- > 1;) {
      if (static_cast<double>(k - seen[i]) * config_.mpc.dt >
          config_.prediction.max_unseen_seconds + 1e-9) {
        break;
      }
      if (try_anchor(i)) break;
    }
  }
  return anchors;
}

void DynoJeppSystem::WarmStartHorizon(const Eigen::Vector3d& pose,
                                      const Eigen::Vector2d& velocity) {
  const bool warm =
      has_previous_plan_ &&
      (Eigen::Vector2d(previous_plan_.poses[0][0], previous_plan_.poses[0][1]) -
       pose.head<2>())
              .norm() <= config_.mpc.warm_start_max_offset;
  if (!warm) {
    RollOutConstantVelocity(pose, velocity, config_.mpc.dt, &horizon_);
    return;
  }
  ShiftHorizon(previous_plan_, config_.mpc.dt, &horizon_);
}

namespace {

// Adds the solve r that followed *into to it: counts and times summed, the
// final cost r's (a true cost of the whole problem, as every stage's). The
// termination and message stay *into's; the callers merge those.
void AddFollowingSolve(const SolveReport& r, SolveReport* into) {
  into->rounds += r.rounds;
  into->iterations += r.iterations;
  into->successful_steps += r.successful_steps;
  into->unsuccessful_steps += r.unsuccessful_steps;
  into->final_cost = r.final_cost;
  into->true_cost_evaluations += r.true_cost_evaluations;
  into->reevaluated_residual_blocks += r.reevaluated_residual_blocks;
  into->time_seconds += r.time_seconds;
  into->preprocessor_seconds += r.preprocessor_seconds;
  into->residual_seconds += r.residual_seconds;
  into->jacobian_seconds += r.jacobian_seconds;
  into->linear_solver_seconds += r.linear_solver_seconds;
  into->linear_solver_iterations += r.linear_solver_iterations;
}

}  // namespace

bool DynoJeppSystem::StagedEstimation() const {
  return config_.flow == FlowConfig::kDecoupled ||
         (config_.strategy == SolveStrategy::kModuleSweep &&
          config_.flow != FlowConfig::kUndirected);
}

SolveReport DynoJeppSystem::SolveStage(
    const std::vector<Module>& variable_modules,
    int max_rounds,
    bool resolve,
    bool objects_only) {
  Window& window = estimator_.window();
  ceres::Problem& problem = window.problem();
  // A stage without the estimation blocks is solved on its own factors
  // (Window::SubProblem: the same reduced program, so the same solve; README
  // "Performance", session 11) rather than on the whole window with the
  // rest held, which Ceres would reduce by a pass over every factor.
  const bool subproblem =
      config_.downstream_subproblems && !objects_only &&
      std::find(variable_modules.begin(),
                variable_modules.end(),
                Module::kEstimation) == variable_modules.end();
  // One pass over the window's blocks, then Ceres directly: this runs over
  // every block of the window for each stage.
  // SchurLm takes the stage's variable blocks as a list; whether it
  // supports the stage's options is known below, so until then the held
  // blocks are only collected (frozen only if Ceres solves after all).
  bool native = config_.native_estimation && !objects_only &&
                variable_modules.size() == 1 &&
                variable_modules[0] == Module::kEstimation &&
                config_.policy != DirectedPolicy::kFrozenAtLinearisation;
  std::vector<double*> held_for_native;
  std::vector<double*> frozen;
  std::vector<Key> variable;
  int variable_objects = 0;
  // Holds a variable block for this stage (set variable again at its end).
  auto freeze = [&problem, &frozen](double* data) {
    if (problem.IsParameterBlockConstant(data)) return;
    problem.SetParameterBlockConstant(data);
    frozen.push_back(data);
  };
  // Ceres is asked whether a block is constant (a map lookup) only where
  // it matters: a held block is not, for a sub-problem (which lists the
  // variable blocks) or SchurLm (asked if it falls back to Ceres, below).
  for (const BlockInfo* info : window.Blocks()) {
    const Key& key = info->key;
    const bool held = objects_only && key.symbol != MotionKey(0, 0).symbol &&
                      key.symbol != DynamicPointKey(0, 0).symbol;
    if (held || std::find(variable_modules.begin(),
                          variable_modules.end(),
                          info->module) == variable_modules.end()) {
      if (subproblem) continue;  // it lists the variable blocks
      if (native) {
        held_for_native.push_back(info->data);
        continue;
      }
      freeze(info->data);
    } else {
      if (problem.IsParameterBlockConstant(info->data)) continue;
      if (objects_only) ++variable_objects;
      if (subproblem || native) variable.push_back(key);
    }
  }
  if (objects_only && variable_objects == 0) {
    for (double* data : frozen) problem.SetParameterBlockVariable(data);
    return SolveReport{};  // nothing to refine (no rounds)
  }
  ceres::Solver::Options options = config_.solver;
  std::unique_ptr<RemainingDecreaseCallback> converged;
  std::unique_ptr<SuccessfulStepLimitCallback> step_limit;
  if (StagedEstimation() && variable_modules.size() < 3) {
    int cap = 0;
    double ftol = 0.0;
    double radius = 0.0;
    double remaining = 0.0;
    int linear_cap = 0;
    int step_cap = 0;
    std::optional<ceres::LinearSolverType> linear;
    bool first = true;
    // A cap over several modules: the largest, none (0) if one has none.
    auto largest_cap = [&first](int combined, int module_cap) {
      return (first || (combined > 0 && module_cap > 0))
                 ? std::max(combined, module_cap)
                 : 0;
    };
    for (Module m : variable_modules) {
      const DynoJeppConfig::StageOptions& o =
          m == Module::kEstimation   ? config_.estimation_stage
          : m == Module::kPrediction ? config_.prediction_stage
                                     : config_.planning_stage;
      cap = largest_cap(cap, o.max_num_iterations);
      ftol =
          first ? o.function_tolerance : std::min(ftol, o.function_tolerance);
      linear =
          first || linear == o.linear_solver ? o.linear_solver : std::nullopt;
      radius = std::max(radius, o.initial_trust_region_radius);
      remaining = first ? o.remaining_decrease_tolerance
                        : std::min(remaining, o.remaining_decrease_tolerance);
      linear_cap = largest_cap(linear_cap, o.max_linear_solver_iterations);
      step_cap = largest_cap(step_cap, o.max_successful_steps);
      first = false;
    }
    if (linear_cap > 0) {
      options.max_linear_solver_iterations =
          std::min(options.max_linear_solver_iterations, linear_cap);
      options.min_linear_solver_iterations =
          std::min(options.min_linear_solver_iterations, linear_cap);
    }
    if (cap > 0)
      options.max_num_iterations = std::min(options.max_num_iterations, cap);
    if (ftol > 0.0) options.function_tolerance = ftol;
    if (linear) options.linear_solver_type = *linear;
    if (radius > 0.0 && !resolve) {
      options.initial_trust_region_radius = radius;
      options.max_trust_region_radius =
          std::max(options.max_trust_region_radius, radius);
    }
    if (remaining > 0.0) {
      converged = std::make_unique<RemainingDecreaseCallback>(remaining);
      options.callbacks.push_back(converged.get());
    }
    // The object refinement keeps the estimation stage's linear solver (CG):
    // SPARSE_SCHUR, whose symbolic analysis is redone every solve, cost 2 %
    // more instructions per step on the bench than its ~27 CG iterations.
    if (objects_only) step_cap = config_.object_refinement_steps;
    if (step_cap > 0) {
      step_limit = std::make_unique<SuccessfulStepLimitCallback>(step_cap);
      options.callbacks.push_back(step_limit.get());
    }
  }
  // (SchurLm's exact solvers are for the banded downstream stages: the
  // estimation stage takes it with CG only.)
  if (native && (!SchurLmSupports(options) ||
                 options.linear_solver_type != ceres::ITERATIVE_SCHUR)) {
    native = false;
    for (double* data : held_for_native) freeze(data);
  }
  // SchurLmSolve on the window's stage, with the factors touching no stage
  // block counted (the estimation stage) or not (a sub-problem stage).
  auto native_minimizer = [this, &window, &variable](
                              bool fixed_factors,
                              bool first_candidate_jacobians) {
    return [this, &window, &variable, fixed_factors, first_candidate_jacobians](
               const ceres::Solver::Options& o,
               ceres::Problem*,
               ceres::Solver::Summary* summary) {
      SchurLmSolve(o,
                   &window,
                   variable,
                   summary,
                   fixed_factors,
                   schur_lm_workspace_.get(),
                   first_candidate_jacobians,
                   config_.chain_preconditioner);
    };
  };
  // A sub-problem stage that SchurLm solves is solved on its own factors,
  // as Ceres on the sub-problem, and DirectedSolver reads those factors of
  // the window (sources, true costs) in the sub-problem's order: the
  // sub-problem itself is not built (issue #8).
  const bool native_subproblem =
      subproblem && config_.native_downstream &&
      config_.policy != DirectedPolicy::kFrozenAtLinearisation &&
      SchurLmSupports(options);
  DirectedSolver::Minimizer minimizer;
  if (native) {
    // The estimation stage takes two steps or more (its remaining-decrease
    // criterion needs two decreases): its first candidate's Jacobians are
    // needed anyway. Not the downstream stages, whose ESDF factors' residuals
    // differ by round-off with and without Jacobians (schur_lm.h).
    minimizer = native_minimizer(/*fixed_factors=*/true,
                                 /*first_candidate_jacobians=*/true);
  } else if (native_subproblem) {
    minimizer = native_minimizer(/*fixed_factors=*/false,
                                 /*first_candidate_jacobians=*/false);
  }
  std::unique_ptr<ceres::Problem> stage_problem;
  std::vector<ceres::ResidualBlockId> stage_residuals;
  // A stage on the whole window (the estimation stage): the snapshot looks
  // for its directed factors among the window's directed factors, not among
  // all of its factors (every factor of this system is added through the
  // window).
  std::vector<ceres::ResidualBlockId> directed;
  const std::vector<ceres::ResidualBlockId>* bind_candidates = nullptr;
  if (native_subproblem) {
    stage_residuals = window.StageResiduals(variable);
  } else if (subproblem) {
    stage_problem = window.SubProblem(variable);
  } else {
    directed = window.DirectedFactors();
    bind_candidates = &directed;
  }
  SolveReport report =
      solver_.Solve(options,
                    subproblem && !native_subproblem ? stage_problem.get()
                                                     : &window.problem(),
                    max_rounds >= 1 ? max_rounds : config_.max_rounds,
                    minimizer,
                    native_subproblem ? &stage_residuals : nullptr,
                    bind_candidates);
  for (double* data : frozen) problem.SetParameterBlockVariable(data);
  return report;
}

Status DynoJeppSystem::FinishPendingWork(FrameSummary* summary) {
  if (!config_.defer_marginalization) return Status::Ok();
  return estimator_.FinishMarginalization(summary);
}

StepResult DynoJeppSystem::Step(const StepInput& input) {
  const auto t0 = std::chrono::steady_clock::now();
  const MpcConfig& mpc = config_.mpc;
  const int n = mpc.horizon;
  StepResult result;
  const int64_t k = input.frame.frame;
  result.frame = k;

  // The last known pose, for braking before the frame is in.
  Eigen::Vector3d last_pose = Eigen::Vector3d::Zero();
  if (!estimator_.Frames().empty()) {
    const Result<SE3d> X = estimator_.Pose(estimator_.Frames().back());
    if (X.ok()) {
      result.ego_pose = X.value();
      last_pose = ToPlanar(X.value());
    }
  }
  auto fail = [&](const Eigen::Vector3d& pose, const std::string& reason) {
    result.ego_planar = pose;
    StepResult r = Brake(result, pose, input.velocity, reason);
    r.step_seconds = Seconds(t0);
    return r;
  };
  // The marginalisation the last Step deferred (defer_marginalization) comes
  // first: the window is then as the last Step would have left it.
  if (config_.defer_marginalization && estimator_.MarginalizationPending()) {
    const Status s = estimator_.FinishMarginalization(&result.estimation);
    if (!s.ok()) return fail(last_pose, "estimation: " + s.message());
  }
  if (!input.velocity.allFinite()) {
    return fail(last_pose, "non-finite current velocity");
  }

  // 1. Estimation factors of the frame.
  Window& window = estimator_.window();
  const Status added = estimator_.AddMeasurements(input.frame);
  if (!added.ok()) return fail(last_pose, "estimation: " + added.message());
  track_gate_.Observe(input.frame);
  double* X_k = window.Data(PoseKey(k));
  // The pre-solve pose of the planning heuristics below (path progress,
  // local goal, warm start): the odometry prediction X_{k-1} Z, not the
  // estimator's initial X_k, which EstimatorOptions::align_new_pose moves
  // towards the static points. Measured (issue #8): with the aligned X_k
  // here, test/pipeline's closed-loop exp03 drove 6 cm further by step 99
  // and then stalled (every plan 2-10 mm short of the static clearance after
  // the retry); with the odometry prediction the run is healthy.
  const std::optional<SE3d>& X_odometry = estimator_.OdometryPrediction();
  const Eigen::Vector3d pose_init =
      ToPlanar(X_odometry ? *X_odometry : SE3d::FromArray(X_k));

  auto finish_frame = [&]() {
    window.RemoveModule(Module::kPlanning);
    window.RemoveModule(Module::kPrediction);
    const Status s = estimator_.FinishFrame(&result.estimation,
                                            !config_.defer_marginalization);
    const Result<SE3d> X = estimator_.Pose(k);
    if (X.ok()) {
      result.ego_pose = X.value();
      result.ego_planar = ToPlanar(X.value());
    }
    return s;
  };
  auto fail_after_add = [&](const std::string& reason) {
    const Status s = finish_frame();
    return fail(result.ego_planar,
                s.ok() ? reason : reason + "; estimation: " + s.message());
  };

  // 2. Local goal.
  if (!has_goal_) return fail_after_add(goal_error_);
  LocalGoal carrot = SelectLocalGoal(
      path_, pose_init.head<2>(), config_.lookahead, &progress_);
  if (config_.carrot_in_sight) {
    carrot = VisibleLocalGoal(path_,
                              pose_init.head<2>(),
                              carrot,
                              *esdf_,
                              config_.robot_radius,
                              config_.global_path_spacing);
  }
  result.local_goal = carrot.pose;
  result.goal_is_final = carrot.is_final;
  if (carrot.is_final) result.local_goal[2] = goal_[2];

  const AddFactorFn add =
      MakeFlowAddFactorFn(config_.flow, &solver_, &window, k);
  const int factors_before = window.NumFactors();

  // 3. Prediction.
  std::vector<ObjectPredictionBlocks> predicted;
  std::vector<PredictionAnchor> predicted_anchors;
  std::vector<double> d_ros;
  for (PredictionAnchor anchor : FindAnchors(k, input)) {
    // A fresh or degenerate track is predicted conservatively.
    if (!track_gate_.Trusted(anchor.object, anchor.last_frame) &&
        !MakeConservativeAnchor(config_.prediction, &window, &anchor)) {
      continue;
    }
    // Staged solves re-initialise the predictions after the estimation
    // stage (below); a warm start would only add a large constant to the
    // estimation stage's cost, loosening its relative function tolerance.
    std::map<int64_t, SE3d> warm;
    auto it = previous_predictions_.find(anchor.object);
    if (!StagedEstimation() && it != previous_predictions_.end() &&
        (it->second.L_e.translation() - anchor.L_e.translation()).norm() <
            1e-9) {
      warm = it->second.motions;
    }
    ObjectPredictionBlocks blocks = AddObjectPrediction(
        config_.prediction, anchor, k + n, esdf_, warm, &window, add);
    if (blocks.motions.empty()) continue;
    predicted.push_back(std::move(blocks));
    predicted_anchors.push_back(anchor);
    d_ros.push_back(config_.robot_radius + anchor.radius +
                    config_.dynamic_safety);
  }
  const int after_prediction = window.NumFactors();

  // 4. Planning, on the estimated X_k.
  WarmStartHorizon(pose_init, input.velocity);
  current_velocity_[0] = input.velocity[0];
  current_velocity_[1] = input.velocity[1];
  current_acceleration_[0] = previous_acceleration_[0];
  current_acceleration_[1] = previous_acceleration_[1];
  window.AddExternalBlock(
      kCurrentVelocityKey, Module::kPlanning, k, 2, current_velocity_);
  window.AddExternalBlock(
      kPreviousAccelerationKey, Module::kPlanning, k, 2, current_acceleration_);
  window.SetConstant(kCurrentVelocityKey);
  window.SetConstant(kPreviousAccelerationKey);
  for (int i = 0; i < n; ++i) {
    window.AddExternalBlock(PlannedPoseKey(i + 1),
                            Module::kPlanning,
                            k + i + 1,
                            3,
                            horizon_.poses[i].data());
    window.AddExternalBlock(PlannedVelocityKey(i + 1),
                            Module::kPlanning,
                            k + i + 1,
                            2,
                            horizon_.velocities[i].data());
    window.AddExternalBlock(PlannedAccelerationKey(i),
                            Module::kPlanning,
                            k + i,
                            2,
                            horizon_.accelerations[i].data());
  }
  MpcTask task;
  task.esdf = esdf_;
  task.local_goal = result.local_goal;
  task.stop_at_goal = carrot.is_final;
  result.turn_toward_goal = AimLocalGoal(mpc, pose_init, &task);
  for (size_t j = 0; j < predicted.size(); ++j) {
    PredictedObstacleBlocks o;
    o.L_e = predicted[j].L_e;
    o.d_ros = d_ros[j];
    for (int i = 1; i <= n; ++i)
      o.motions.push_back(predicted[j].Motion(k + i));
    task.obstacles.push_back(std::move(o));
  }
  const MpcFactors planning_factors =
      AddMpcHorizon(mpc,
                    task,
                    {X_k, true, current_velocity_, current_acceleration_},
                    &horizon_,
                    &window.problem(),
                    add);
  const int after_planning = window.NumFactors();
  // C-DynoJEPP: the planned poses push the predictions (owned by
  // prediction, so directed planning -> prediction).
  if (config_.flow == FlowConfig::kCooperative &&
      config_.cooperation_weight > 0.0) {
    for (const PredictedObstacleBlocks& o : task.obstacles) {
      for (int i = 0; i < n; ++i) {
        add(Module::kPrediction,
            DynamicObstacleFactor::Create(
                o.L_e,
                o.d_ros,
                config_.cooperation_weight * mpc.dynamic_obstacle_weight),
            nullptr,
            {horizon_.poses[i].data(), o.motions[i]});
      }
    }
  }
  result.num_prediction_factors = after_prediction - factors_before;
  result.num_planning_factors = after_planning - after_prediction;
  result.num_cooperative_factors = window.NumFactors() - after_planning;

  // 5. Solve (README "The joint step": what "one problem" means per config).
  const auto t_solve = std::chrono::steady_clock::now();
  const std::vector<Module> all = {
      Module::kEstimation, Module::kPrediction, Module::kPlanning};
  std::vector<SolveReport> stages;
  auto stage = [&](const std::vector<Module>& modules,
                   int rounds,
                   bool resolve = false) {
    stages.push_back(SolveStage(modules, rounds, resolve));
    return stages.back().usable();
  };
  // After an estimation stage the predictions start from the roll-out of
  // the *solved* H_{f-1}, H_f (the smoothing factors' optimum) rather than
  // from values made for the unsolved estimate: measured on exp03, starting
  // from those, the prediction stage of the first five predicted steps hit
  // the 100-iteration limit with the predicted chain 36 m off the roll-out.
  // RefreshPrediction also re-decides the map-aware turn end from them.
  auto estimation_stage = [&]() {
    if (!stage({Module::kEstimation}, 1)) return false;
    if (config_.object_refinement_steps > 0) {
      // Reported as part of the estimation stage. A failed refinement
      // leaves the stage's estimate (Ceres does not write back on FAILURE),
      // and so its final cost.
      const SolveReport r = SolveStage({Module::kEstimation}, 1, false, true);
      SolveReport& estimation = stages.back();
      const double cost = estimation.final_cost;
      AddFollowingSolve(r, &estimation);
      if (!r.usable()) estimation.final_cost = cost;
    }
    for (size_t j = 0; j < predicted.size(); ++j) {
      const PredictionAnchor& a = predicted_anchors[j];
      RefreshConservativeAnchor(config_.prediction, a);
      RefreshPrediction(
          config_.prediction, esdf_, a, &window, add, &predicted[j]);
    }
    return true;
  };
  const bool sweep = config_.strategy == SolveStrategy::kModuleSweep;
  switch (config_.flow) {
    case FlowConfig::kUndirected:
      stage(all, 0);
      break;
    case FlowConfig::kDecoupled:
      estimation_stage() && stage({Module::kPrediction, Module::kPlanning}, 0);
      break;
    case FlowConfig::kDirected:
      // A DAG of modules: with the upstream modules solved and held constant
      // each stage's sources are constant, so one round per stage reaches
      // the directed fixed point in one sweep.
      if (sweep) {
        // (No prediction stage without predicted objects: nothing is
        // variable in it.)
        estimation_stage() &&
            (predicted.empty() || stage({Module::kPrediction}, 1)) &&
            stage({Module::kPlanning}, 1);
      } else {
        stage(all, 0);
      }
      break;
    case FlowConfig::kCooperative:
      // Estimation is upstream of both; prediction <-> planning is a cycle
      // (the game), solved in kFrozenPerSolve rounds.
      if (sweep) {
        estimation_stage() &&
            stage({Module::kPrediction, Module::kPlanning}, 0);
      } else {
        stage(all, 0);
      }
      break;
  }
  // The plan check against the predictions (DynoJeppConfig): a plan that
  // drives into a predicted object is solved once more, planning blocks
  // only, with extra (stiffer) dynamic obstacle factors added through the
  // same flow policy; the final check is with the static one below.
  auto object_gap_of = [&](const std::vector<Eigen::Vector3d>& plan) {
    std::vector<PredictedDisc> discs;
    for (size_t j = 0; j < predicted.size(); ++j) {
      PredictedDisc disc;
      disc.radius = predicted_anchors[j].radius;
      for (int i = 1; i <= n; ++i) {
        const double* H = predicted[j].Motion(k + i);
        if (H == nullptr) break;
        disc.centres.push_back(
            (SE3d::FromArray(H) * predicted[j].L_e).translation().head<2>());
      }
      discs.push_back(std::move(disc));
    }
    return MinObjectGap(
        plan, discs, config_.robot_radius, config_.dynamic_check_steps);
  };
  auto horizon_plan = [&]() {
    std::vector<Eigen::Vector3d> plan;
    for (int i = 0; i < n; ++i) {
      const auto& p = horizon_.poses[i];
      plan.emplace_back(p[0], p[1], p[2]);
    }
    return plan;
  };
  // The plan as executed: the planned velocities, clamped to the limits
  // (as the command is), rolled out by Eq. 8 from X_k. The checks take the
  // worse of it and the planned poses: the motion model's pose rows are
  // soft, and measured (test/pipeline/reverse_escape_test.cc) the stiff
  // retry factors slid a stopped forward-only plan 1.5 m backward, away
  // from an oncoming object, with every planned v within -0.03 m/s: the
  // plan passed the check while the robot stood still and was driven into.
  Eigen::Vector2d check_velocity_min = mpc.velocity_min;
  auto executed_plan = [&]() {
    std::vector<Eigen::Vector3d> plan;
    Eigen::Vector3d x = ToPlanar(SE3d::FromArray(X_k));
    for (int i = 0; i < n; ++i) {
      Eigen::Vector2d v(horizon_.velocities[i][0], horizon_.velocities[i][1]);
      for (int c = 0; c < 2; ++c)
        v[c] = std::clamp(v[c], check_velocity_min[c], mpc.velocity_max[c]);
      x = UnicyclePropagate(x, v, mpc.dt);
      plan.push_back(x);
    }
    return plan;
  };
  auto object_gap = [&]() {
    const PlanObjectGap planned = object_gap_of(horizon_plan());
    if (!config_.check_executed_rollout) return planned;
    const PlanObjectGap executed = object_gap_of(executed_plan());
    return executed.gap < planned.gap ? executed : planned;
  };
  const double static_threshold =
      config_.static_footprint_check
          ? FootprintClearance(config_.robot_radius, esdf_->resolution()) +
                config_.static_collision_margin
          : mpc.collision_clearance;
  auto clearance_of = [&](const std::vector<Eigen::Vector3d>& plan) {
    return MinClearanceAlong(
        *esdf_, ToPlanar(SE3d::FromArray(X_k)), plan, esdf_->resolution() / 2);
  };
  auto plan_clearance = [&]() {
    const double planned = clearance_of(horizon_plan());
    return config_.check_executed_rollout
               ? std::min(planned, clearance_of(executed_plan()))
               : planned;
  };
  // The executed roll-out's clearance, for the final check (step 6).
  double executed_clearance = std::numeric_limits<double>::infinity();
  const bool stages_usable =
      std::all_of(stages.begin(), stages.end(), [](const SolveReport& r) {
        return r.usable();
      });
  const bool check_objects =
      config_.dynamic_collision_check && !predicted.empty();
  if (stages_usable) {
    if (check_objects) result.object_gap = object_gap();
    const bool object_fails =
        check_objects &&
        result.object_gap.gap < config_.dynamic_collision_margin;
    const bool static_fails = plan_clearance() < static_threshold;
    const bool retry_objects =
        check_objects && config_.dynamic_retry_weight > 0.0;
    const bool retry_static = config_.static_retry_weight > 0.0;
    if ((object_fails || static_fails) && (retry_objects || retry_static)) {
      // Both sets of stiffer factors, whichever check failed: a retry that
      // stiffens one kind alone pushes the plan into the other.
      if (retry_objects) {
        for (const PredictedObstacleBlocks& o : task.obstacles) {
          for (int i = 0; i < n && i < static_cast<int>(o.motions.size());
               ++i) {
            if (o.motions[i] == nullptr) continue;
            add(Module::kPlanning,
                DynamicObstacleFactor::Create(
                    o.L_e, o.d_ros, config_.dynamic_retry_weight),
                nullptr,
                {horizon_.poses[i].data(), o.motions[i]});
          }
        }
      }
      if (retry_static) {
        for (int i = 0; i < n; ++i) {
          add(Module::kPlanning,
              StaticObstacleFactor::Create(
                  esdf_, mpc.d_os, config_.static_retry_weight),
              nullptr,
              {horizon_.poses[i].data()});
        }
      }
      result.dynamic_retry = true;
      if (stage({Module::kPlanning}, 1, /*resolve=*/true) && check_objects)
        result.object_gap = object_gap();
    }
    // The reverse escape (DynoJeppConfig::reverse_escape_speed): the plan
    // still fails a check and braking would meet a predicted object too.
    const bool plan_fails =
        (check_objects &&
         result.object_gap.gap < config_.dynamic_collision_margin) ||
        plan_clearance() < static_threshold;
    if (plan_fails && check_objects && config_.reverse_escape_speed > 0.0 &&
        input.velocity[0] <= config_.reverse_escape_max_speed &&
        stages.back().usable()) {
      const Eigen::Vector3d x_k = ToPlanar(SE3d::FromArray(X_k));
      std::vector<Eigen::Vector3d> brake_poses;
      std::vector<Eigen::Vector2d> brake_v, brake_a;
      BrakingRollOut(
          mpc, x_k, input.velocity, &brake_poses, &brake_v, &brake_a);
      if (object_gap_of(brake_poses).gap < config_.dynamic_collision_margin) {
        // The velocity limits with v_min = -reverse_escape_speed.
        Eigen::Vector2d v_min = mpc.velocity_min;
        v_min[0] = std::min(v_min[0], -config_.reverse_escape_speed);
        for (ceres::ResidualBlockId id : planning_factors.velocity_limits)
          window.RemoveFactor(id);
        for (int i = 0; i < n; ++i) {
          add(Module::kPlanning,
              LimitFactor::Create(v_min, mpc.velocity_max, mpc.limit_weight),
              nullptr,
              {horizon_.velocities[i].data()});
        }
        // Warm start: brake into reverse at the largest deceleration, no
        // turning (a forward plan already failed the checks).
        Eigen::Vector2d v = input.velocity;
        Eigen::Vector3d x = x_k;
        for (int i = 0; i < n; ++i) {
          const double v_next =
              std::max(v[0] + mpc.acceleration_min[0] * mpc.dt, v_min[0]);
          const Eigen::Vector2d a((v_next - v[0]) / mpc.dt, -v[1] / mpc.dt);
          v = Eigen::Vector2d(v_next, 0.0);
          x = UnicyclePropagate(x, v, mpc.dt);
          horizon_.poses[i] = {x[0], x[1], x[2]};
          horizon_.velocities[i] = {v[0], v[1]};
          horizon_.accelerations[i] = {a[0], a[1]};
        }
        result.reverse_escape_tried = true;
        check_velocity_min = v_min;
        if (stage({Module::kPlanning}, 1, /*resolve=*/true)) {
          result.object_gap = object_gap();
          result.reverse_escape =
              result.object_gap.gap >= config_.dynamic_collision_margin &&
              plan_clearance() >= static_threshold;
        }
        if (!result.reverse_escape) check_velocity_min = mpc.velocity_min;
      }
    }
    if (config_.check_executed_rollout)
      executed_clearance = clearance_of(executed_plan());
  }

  result.solve = stages.front();
  if (stages.size() > 1) {
    // The downstream stages as one report.
    SolveReport down = stages[1];
    for (size_t i = 2; i < stages.size(); ++i) {
      const SolveReport& r = stages[i];
      AddFollowingSolve(r, &down);
      if (!r.usable() || down.usable()) {
        down.termination = r.termination;
        down.message = r.message;
      }
    }
    result.downstream_solve = down;
  }
  result.stages = stages;
  result.solve_seconds = Seconds(t_solve);
  result.iterations = result.solve.iterations;
  result.rejected_steps = result.solve.unsuccessful_steps;
  if (result.downstream_solve) {
    result.iterations += result.downstream_solve->iterations;
    result.rejected_steps += result.downstream_solve->unsuccessful_steps;
  }

  // 6. Check the solve and the plan.
  std::string failure;
  for (const SolveReport* r :
       {&result.solve,
        result.downstream_solve ? &*result.downstream_solve : nullptr}) {
    if (r == nullptr) continue;
    if (!r->usable()) {
      failure = std::string("solver failed (") +
                ceres::TerminationTypeToString(r->termination) +
                "): " + r->message;
    } else if (r->iterations <= r->rounds &&
               r->termination != ceres::CONVERGENCE) {
      // Ceres counts iteration 0 of every round as a step: none was taken.
      failure = "solver made no iteration (" + r->message + ")";
    }
  }
  bool finite = AllFinite(X_k, kPoseSize);
  for (int i = 0; i < n; ++i) {
    finite = finite && AllFinite(horizon_.poses[i].data(), 3) &&
             AllFinite(horizon_.velocities[i].data(), 2) &&
             AllFinite(horizon_.accelerations[i].data(), 2);
  }
  for (const ObjectPredictionBlocks& p : predicted) {
    for (const double* H : p.motions)
      finite = finite && AllFinite(H, kPoseSize);
  }
  if (failure.empty() && !finite) failure = "non-finite solution";

  // Predictions (read before their blocks leave).
  std::map<int64_t, PredictionState> predictions;
  if (failure.empty()) {
    for (size_t j = 0; j < predicted.size(); ++j) {
      const ObjectPredictionBlocks& p = predicted[j];
      ObjectPrediction out;
      out.object = p.object;
      out.last_estimate_frame = p.first_frame - 1;
      out.L_e = p.L_e;
      out.d_ros = d_ros[j];
      out.trusted_motion = !predicted_anchors[j].conservative;
      PredictionState& state = predictions[p.object];
      state.L_e = p.L_e;
      for (size_t i = 0; i < p.motions.size(); ++i) {
        const int64_t t = p.first_frame + static_cast<int64_t>(i);
        const SE3d H = SE3d::FromArray(p.motions[i]);
        state.motions[t] = H;
        if (t <= k) continue;
        out.frames.push_back(t);
        out.motions.push_back(H);
        out.poses.push_back(H * p.L_e);
      }
      result.predictions.push_back(std::move(out));
    }
  }

  const Status finished = finish_frame();
  if (!finished.ok() && failure.empty()) {
    failure = "estimation: " + finished.message();
  }
  for (int64_t object : estimator_.Objects()) {
    const std::vector<int64_t>& seen = estimator_.ObjectFrames(object);
    if (seen.empty()) continue;
    ObjectEstimate e;
    e.object = object;
    e.frame = seen.back();
    e.in_view = e.frame == k;
    const Result<SE3d> L = estimator_.ObjectPose(object, e.frame);
    const Result<SE3d> H = estimator_.Motion(object, e.frame);
    if (!L.ok() || !H.ok()) continue;
    e.L = L.value();
    e.H = H.value();
    const Result<SE3d> W = estimator_.FrameToFrameMotion(object, e.frame);
    if (W.ok()) e.frame_to_frame = W.value();
    result.objects.push_back(e);
  }
  if (!failure.empty()) {
    previous_predictions_.clear();
    return fail(result.ego_planar, failure);
  }

  result.plan_poses.resize(n);
  result.plan_velocities.resize(n);
  result.plan_accelerations.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& p = horizon_.poses[i];
    result.plan_poses[i] = Eigen::Vector3d(p[0], p[1], p[2]);
    result.plan_velocities[i] =
        Eigen::Vector2d(horizon_.velocities[i][0], horizon_.velocities[i][1]);
    result.plan_accelerations[i] = Eigen::Vector2d(
        horizon_.accelerations[i][0], horizon_.accelerations[i][1]);
  }
  result.min_plan_clearance =
      std::min(MinClearanceAlong(*esdf_,
                                 result.ego_planar,
                                 result.plan_poses,
                                 esdf_->resolution() / 2),
               executed_clearance);
  if (result.min_plan_clearance < static_threshold) {
    std::ostringstream s;
    s << "plan collides: clearance " << result.min_plan_clearance << " m < "
      << static_threshold << " m"
      << (result.reverse_escape_tried ? " (after the retry and the reverse "
                                        "escape)"
          : result.dynamic_retry      ? " (after the retry)"
                                      : "");
    previous_predictions_.clear();
    return fail(result.ego_planar, s.str());
  }
  if (config_.dynamic_collision_check &&
      result.object_gap.gap < config_.dynamic_collision_margin) {
    const PlanObjectGap& g = result.object_gap;
    std::ostringstream s;
    s << "plan meets predicted object " << predicted[g.object].object
      << " at frame " << k + 1 + g.step << ": gap " << g.gap << " m < "
      << config_.dynamic_collision_margin << " m"
      << (result.reverse_escape_tried ? " (after the retry and the reverse "
                                        "escape)"
          : result.dynamic_retry      ? " (after the retry)"
                                      : "");
    previous_predictions_.clear();
    return fail(result.ego_planar, s.str());
  }

  // The command, clamped to the limits (as MpcPlanner::Plan; the lowered
  // v_min of an executed reverse escape, which the checks used too).
  const Eigen::Vector2d& velocity_min = check_velocity_min;
  for (int i = 0; i < 2; ++i) {
    const double a = std::clamp(result.plan_accelerations[0][i],
                                mpc.acceleration_min[i],
                                mpc.acceleration_max[i]);
    const double v_next = std::clamp(
        input.velocity[i] + a * mpc.dt, velocity_min[i], mpc.velocity_max[i]);
    result.acceleration[i] = std::clamp((v_next - input.velocity[i]) / mpc.dt,
                                        mpc.acceleration_min[i],
                                        mpc.acceleration_max[i]);
    result.velocity[i] = input.velocity[i] + result.acceleration[i] * mpc.dt;
  }
  result.ok = true;
  previous_plan_ = horizon_;
  has_previous_plan_ = true;
  previous_acceleration_ = result.acceleration;
  previous_predictions_ = std::move(predictions);
  result.step_seconds = Seconds(t0);
  return result;
}

}  // namespace dynojepp
