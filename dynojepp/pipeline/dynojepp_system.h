// The joint DynoJEPP step (paper Sec. V, Fig. 5; DESIGN.md §2, §4):
// estimation, prediction and planning blocks in ONE ceres::Problem per step
// (the Estimator's Window), the information flow between them set by one
// switch, FlowConfig (graph/flow_policy.h).
//
// Step(input), for frame k:
//  1. the Estimator adds the frame's variables and factors
//     (Estimator::AddMeasurements; no solve yet);
//  2. the carrot on the global path (computed once per goal, SetGoal) from
//     the odometry-propagated pose is the local goal;
//  3. prediction: for every object with two consecutive motion estimates
//     H_{f-1}, H_f (f = k in view, f < k for up to max_unseen_seconds after
//     it left the view), predicted H_{f+1..k+N}
//     (prediction/object_predictor.h); with a single joint solve
//     warm-started from the previous step's prediction, with a separate
//     estimation stage (kModuleSweep, decoupled) re-initialised after it to
//     the constant-velocity roll-out of the solved H_{f-1}, H_f;
//  4. planning: the MPC horizon (planning/mpc_planner.h) on the estimated
//     SE(3) pose block X_k, with the known v_k and a_{k-1} as constant
//     blocks, warm-started from the previous plan shifted one step, and a
//     dynamic obstacle factor (Eq. 11, owned by planning) between x_{k+i} and
//     every predicted H_{k+i}; under `cooperative` also the same factor owned
//     by prediction, weighted by cooperation_weight (settable between steps);
//  5. every factor enters through MakeFlowAddFactorFn(config.flow, ...):
//     identical factors and covariances in every config (cooperative adds
//     its C-factors), directedness chosen when a factor is added;
//  6. solve (SolveStrategy below; the DirectedSolver, kFrozenPerSolve):
//     undirected in one solve; decoupled in two (estimation alone with
//     prediction + planning blocks constant, then prediction + planning
//     with the estimation blocks constant); directed and cooperative, by
//     default (kModuleSweep), module by module in the flow graph's
//     topological order (directed: estimation, prediction, planning;
//     cooperative: estimation, then the prediction <-> planning game), or
//     (kJointLM) in one solve over all modules;
//  7. the results are read, the prediction and planning blocks and factors
//     are removed (they never enter the marginalisation prior), and the
//     Estimator reads back its estimates and marginalises
//     (Estimator::FinishFrame; with defer_marginalization, after the
//     command: FinishPendingWork or the next Step's first act).
// The command is a_k (and v_{k+1} = v_k + a_k dt), clamped to the limits as
// MpcPlanner does. Any failure (bad input, estimator error, no global path,
// failed or empty solve, non-finite plan, plan entering an obstacle, plan
// meeting a predicted object after the retry, see dynamic_collision_check)
// returns the braking command a = clamp(-v_k / dt) with ok = false and a
// reason.
#ifndef DYNOJEPP_PIPELINE_DYNOJEPP_SYSTEM_H_
#define DYNOJEPP_PIPELINE_DYNOJEPP_SYSTEM_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/solver.h"
#include "dynojepp/estimation/estimator.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/graph/schur_lm.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/planning/mpc_planner.h"
#include "dynojepp/prediction/object_predictor.h"
#include "dynojepp/prediction/track_gate.h"

namespace dynojepp {

// How the joint problem of one step is solved (all in the same
// ceres::Problem, the Estimator's Window; README "The joint step" says what
// "one problem" means per config). Measured (dynojepp_bench_joint: exp03,
// 100 steps, reduced landmarks, window 10, tolerances 1e-15/1e-14/1e-13,
// 2 shared cores at load 8-10; per step):
//   directed     sweep  35 iterations (9 rejected), solve median 142 ms,
//                       estimate 1.1e-7 from estimation-only
//                joint  72 iterations (15 rejected), median 504 ms, 1.1e-7
//   cooperative  sweep  55 (10), 199 ms, 8.7e-8;  joint 80 (17), 469 ms, 1.1e-7
// (same median final cost, 247.185, in all four). The test's closed loop
// driven by kJointLM ends 2.8e-6 away; before predictions were re-initialised
// after the estimation stage, kJointLM ended 0.28 away. kModuleSweep is exact
// by construction and about 3x faster: the default.
enum class SolveStrategy {
  // One Ceres solve per module, in the topological order of the flow graph,
  // each with the other modules' blocks constant: directed = estimation,
  // then prediction, then planning; cooperative = estimation, then the
  // prediction <-> planning game (kFrozenPerSolve rounds); decoupled =
  // estimation, then prediction + planning; undirected = one solve.
  kModuleSweep,
  // One DirectedSolver solve over all modules at once (one damping, one
  // accept/reject test, one set of termination tests for everything);
  // decoupled keeps its two stages.
  kJointLM,
};
const char* SolveStrategyName(SolveStrategy strategy);

struct DynoJeppConfig {
  FlowConfig flow = FlowConfig::kDirected;
  // C-DynoJEPP: the cooperative factors' weight is cooperation_weight *
  // mpc.dynamic_obstacle_weight (the paper sweeps 1e-4 ... 0.5). May be
  // changed between steps (set_cooperation_weight); the factors are rebuilt
  // every step.
  double cooperation_weight = 0.1;

  // Defaults as EstimatorOptions (point_marginalization = kMarginalizeTracks,
  // see the constructor).
  EstimatorOptions estimator;
  MpcConfig mpc;
  PredictionConfig prediction;  // smoothing_covariance: see estimator below
  // Which objects' motions may be rolled forward (prediction/track_gate.h).
  TrackGateConfig track_gate;
  GlobalPlannerOptions global_planner;

  // Carrot distance along the global path (m); default 0.8 v_max N dt as the
  // planning benchmark.
  double lookahead = 2.4;
  double global_path_spacing = 0.1;  // resampling of the global path (m)
  // Pull the carrot back along the path until the robot has it in sight
  // (planning/global_planner.h VisibleLocalGoal, clearance robot_radius).
  bool carrot_in_sight = true;
  // d_ros = robot_radius + object radius + dynamic_safety.
  double robot_radius = 0.3;
  double dynamic_safety = 0.15;
  // Object radius when the caller gives none for an object.
  double default_object_radius = 0.3;
  // The plan check against the predictions (MinObjectGap over the first
  // dynamic_check_steps planned poses): a plan whose surface gap to a
  // predicted object is below dynamic_collision_margin is solved once more
  // (planning blocks only) with extra dynamic obstacle factors of weight
  // dynamic_retry_weight (0: no retry); if it still fails the check, the
  // step brakes (ok = false). The dynamic obstacle factors are soft hinges
  // (Eq. 11): their optimum may sit inside d_ros, and without this check a
  // plan through a predicted object was executed (exp07_turn_into_aisle).
  bool dynamic_collision_check = true;
  double dynamic_collision_margin = 0.05;  // m
  int dynamic_check_steps = 30;
  double dynamic_retry_weight = 300.0;
  // The static plan check: the ESDF along the plan must stay at or above
  // FootprintClearance(robot_radius, resolution) + static_collision_margin
  // (planning/mpc_planner.h: the robot's disc off every occupied cell), or,
  // with static_footprint_check = false, at or above mpc.collision_clearance
  // (0: only the centre). A plan failing it is re-solved like a plan meeting
  // a predicted object, and the step brakes if it still fails. The retry
  // (for either check) adds stiffer static obstacle factors (weight
  // static_retry_weight, 0: none) to the stiffer dynamic ones: measured in
  // the randomised sweep (session 3) the dynamic-only retry traded the wall
  // for the object (plans at ESDF 0.01-0.2 m, executed: the centre check
  // passed), and 10 of 11 static collisions came from plans below the
  // footprint clearance.
  bool static_footprint_check = true;
  double static_collision_margin = 0.02;  // m
  double static_retry_weight = 300.0;
  // The reverse escape (m/s; <= 0: off). The MPC is forward only
  // (MpcConfig::velocity_min, the camera looks forward), so a robot that
  // stops in an aisle in front of an object that does not yield is driven
  // into (session-4 sweep: 9 of 18 object collisions with the ego stopped).
  // When the plan still fails a check after the retry and the braking
  // roll-out (a = BrakingAcceleration until stopped, then standing) would
  // also come within dynamic_collision_margin of a predicted object, the
  // planning stage is solved once more with the velocity limits' v_min
  // lowered to -reverse_escape_speed (warm-started from a roll-out that
  // brakes into reverse); the escape plan is executed if it passes both
  // plan checks (the object gap and the static footprint check), else the
  // step brakes as before. The command is clamped to the lowered limit.
  // Off by default: measured in the randomised sweep (session 4, 200 runs,
  // data/results/sweep_random200_directed_s4_escape.md) the escape with the
  // executed roll-out check below cut success from 176 to 159 (object
  // collisions 18 -> 35; the escape also fired while driving forward
  // at 0.45 m/s). Only while v_k <= reverse_escape_max_speed (m/s): a
  // (nearly) stopped or already reversing robot.
  double reverse_escape_speed = 0.0;
  double reverse_escape_max_speed = 0.1;
  // The plan checks also take the executed roll-out (the planned velocities
  // clamped to the limits, Eq. 8 from X_k): the motion model's pose rows are
  // soft, and the stiff retry factors can slide a stopped forward-only plan
  // backward (measured 1.5 m, every planned v within -0.03 m/s): the plan
  // passes the check while the robot stands still. Off by default (see
  // above).
  bool check_executed_rollout = false;
  // Copy estimator.smoothing_covariance into prediction (the same covariance
  // in both modules).
  bool prediction_uses_estimator_smoothing = true;

  // The joint solve (defaults set by the constructor: LM, SPARSE_SCHUR,
  // 30 iterations, gradient tolerance 1e-8, JACOBI for the iterative
  // solvers, one thread, silent).
  ceres::Solver::Options solver;
  // Overrides of `solver` for the stages of a staged solve (kModuleSweep's
  // estimation / prediction / planning stages; decoupled's estimation stage
  // and its prediction + planning stage, which takes the larger cap and the
  // linear solver both modules agree on). Zero / unset: `solver`'s. The
  // iteration cap is min(cap, solver.max_num_iterations), so a caller that
  // lowers solver.max_num_iterations (fault injection) still caps every
  // stage. Defaults: see the constructor (estimation: ITERATIVE_SCHUR).
  // initial_trust_region_radius: Ceres' initial LM radius of the stage
  // (0, the default: solver's; a stage over several modules takes the
  // largest). The plan-check retry and the reverse escape re-solve the
  // planning stage from a plan far from their optimum and keep the solver's
  // radius (with 1e6 for them too, test/pipeline's reverse escape test
  // collided). Planning 1e6 (4 LM iterations per step on the bench instead
  // of 7) is not the default: README "Performance", session 6.
  // remaining_decrease_tolerance: an absolute stopping criterion next to
  // Ceres' relative ones (RemainingDecreaseCallback: the stage ends once the
  // extrapolated cost decrease still to come is at most this, in cost units;
  // 0: off; a stage over several modules uses it only when all of them do,
  // with the smallest). Default: the estimation stage's 0.01 (the remaining
  // step within sqrt(0.02) ~ 0.14 sigma of the whole window state), see the
  // constructor.
  // max_linear_solver_iterations: a cap on the CG iterations per LM
  // iteration of the iterative linear solvers (0: solver's; a stage over
  // several modules takes the largest, none if one has none). Default: the
  // estimation stage's 20 (README "Performance", session 8).
  // max_successful_steps: the stage ends after this many accepted LM steps
  // (SuccessfulStepLimitCallback; rejected steps do not count; 0: no limit;
  // a stage over several modules takes the largest, none if one has none).
  // Default 0 everywhere; with initial_trust_region_radius 1e8 a stage of
  // one or two Gauss-Newton-like steps per frame (README "Performance",
  // session 9: 4-32 % fewer instructions per step, with the accuracy and
  // robustness costs measured there).
  struct StageOptions {
    int max_num_iterations = 0;
    double function_tolerance = 0.0;
    std::optional<ceres::LinearSolverType> linear_solver;
    double initial_trust_region_radius = 0.0;
    double remaining_decrease_tolerance = 0.0;
    int max_linear_solver_iterations = 0;
    int max_successful_steps = 0;
  };
  StageOptions estimation_stage;
  StageOptions prediction_stage;
  StageOptions planning_stage;
  // After the estimation stage of a staged solve, this many accepted LM steps
  // on the objects' blocks alone (motions H and dynamic points m; the ego
  // poses and static points held), with the estimation stage's options; 0
  // (the default): none. Reported as part of the estimation stage
  // (StepResult::stages[0]). Meant for estimation_stage.max_successful_steps
  // 1: one full step leaves the objects' bilinear H m terms short of their
  // optimum, and this finishes them at about a third of the price of a
  // second full step. Not the default: one step + 2 here needs 12 % fewer
  // instructions per step on the bench than the default estimation stage,
  // with the closed-loop motion errors within a few per cent, but recovers
  // from a 1 m odometry spike in three frames instead of one (README
  // "Performance", session 9).
  int object_refinement_steps = 0;
  SolveStrategy strategy = SolveStrategy::kModuleSweep;
  DirectedPolicy policy = kDefaultDirectedPolicy;
  int max_rounds = 5;  // kFrozenPerSolve re-solves (joint / game stages)
  // Solve every stage without the estimation blocks (directed: prediction,
  // planning; decoupled and cooperative: prediction + planning; the plan
  // check's and the reverse escape's re-solves) on a problem of its own
  // factors (Window::SubProblem) instead of the whole window with the other
  // blocks held: the same reduced program and so the same solve (bit for
  // bit), without Ceres' pass over the window's ~7500 factors to reduce it
  // and evaluate the held ones' cost (README "Performance", session 11).
  // Such a stage's SolveReport costs are then those of its own factors
  // (the held factors' constant cost is not in them). False: the whole
  // window (bench ablation "fullstages").
  bool downstream_subproblems = true;
  // Minimise the estimation stage with SchurLmSolve (graph/schur_lm.h: the
  // same problem and algorithm as Ceres' LM with ITERATIVE_SCHUR + JACOBI,
  // the same eliminated blocks and column order, without Ceres' generic
  // per-solve and per-factor work) instead of ceres::Solve (README
  // "Performance", session 12): the same solver up to round-off, 0.39 of
  // the estimation stage's instructions on the bench. Ceres is used when
  // the stage's options are not SchurLm's (SchurLmSupports: e.g. another
  // linear solver) and under DirectedPolicy::kFrozenAtLinearisation. False:
  // always Ceres (bench ablation "ceres").
  bool native_estimation = true;
  // Minimise the downstream stages solved on their own factors (see
  // downstream_subproblems: prediction, planning, the plan check's and the
  // reverse escape's re-solves) with SchurLmSolve too, when their options
  // are SchurLm's: with the exact linear solvers they use (SPARSE_SCHUR by
  // default) SchurLm takes the exact LM step over the envelope of J^T J, so
  // the steps are Ceres' up to round-off (README "Performance", session
  // 13). False: Ceres (bench ablation "ceresdown").
  bool native_downstream = true;
  // The native estimation stage's CG preconditions each object's motions
  // (one chain per object, Estimator) together instead of block by block
  // (SchurLmSolve's chain_preconditioner). Off by default: measured (README
  // "Performance", session 23) it halves the estimation stage's CG
  // iterations on the reference scene (14 -> 7 per frame; the step 0.89-0.91
  // in a quiet phase), but the closed loop loses: 195 -> 187 of 200 runs
  // reach the goal, as with a tighter JACOBI CG (eta 0.01: 186), while a
  // round-off perturbation of the default keeps 194. True: bench ablation
  // "chain".
  bool chain_preconditioner = false;
  // Step returns the command before the sliding window's marginalisation of
  // its oldest frame, which waits for DynoJeppSystem::FinishPendingWork (the
  // caller's idle time after sending the command) or, if that was not
  // called, runs at the start of the next Step. The window at every solve,
  // and so every estimate and command, is the same as without it: only
  // when the marginalisation runs changes, and with it the command's
  // latency (README "Performance", session 24). A marginalisation that
  // fails fails the Step it runs in (or FinishPendingWork), not the one
  // whose frame it marginalises.
  bool defer_marginalization = false;
  // DirectedSolver::set_evaluate_true_costs: re-evaluate every stage's
  // initial and final cost with Problem::Evaluate instead of taking them from
  // Ceres where they are the same (bench ablation "truecost").
  bool evaluate_true_costs = false;

  DynoJeppConfig();
};

// The input of one step: the frame's measurements and the known ego state.
struct StepInput {
  FrameInput frame;
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // v_k = (v, w) executed
  // Known object radii (m) by object id; others use default_object_radius.
  std::map<int64_t, double> object_radii;
};

struct ObjectEstimate {
  int64_t object = 0;
  int64_t frame = 0;                   // last frame with a motion estimate
  bool in_view = false;                // estimated at this step's frame
  SE3d L;                              // object pose L_f = H_f L_e
  SE3d H;                              // H_f (relative to its keyframe)
  std::optional<SE3d> frame_to_frame;  // ^W_{f-1}H_f when available
};

struct ObjectPrediction {
  int64_t object = 0;
  int64_t last_estimate_frame = 0;  // f
  SE3d L_e;
  double d_ros = 0.0;
  // False when the object's motion was not trusted (prediction/track_gate.h)
  // and it was predicted by the conservative centroid roll-out.
  bool trusted_motion = true;
  // Frames k+1..k+N: predicted motions and object poses L = H L_e.
  std::vector<int64_t> frames;
  std::vector<SE3d> motions;
  std::vector<SE3d> poses;
};

struct StepResult {
  bool ok = false;
  std::string reason;  // empty when ok
  int64_t frame = 0;

  // The command for the step k -> k+1 (braking when !ok).
  Eigen::Vector2d acceleration = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();

  SE3d ego_pose;                                         // X_k estimate
  Eigen::Vector3d ego_planar = Eigen::Vector3d::Zero();  // ToPlanar(X_k)
  std::vector<ObjectEstimate> objects;
  std::vector<ObjectPrediction> predictions;

  // The plan x_{k+1..k+N}, v_{k+1..k+N}, a_{k..k+N-1} (braking roll-out on
  // failure) and its clearance.
  std::vector<Eigen::Vector3d> plan_poses;
  std::vector<Eigen::Vector2d> plan_velocities;
  std::vector<Eigen::Vector2d> plan_accelerations;
  double min_plan_clearance = 0.0;
  // The plan check against the predictions (DynoJeppConfig): the smallest
  // surface gap of the executed plan (+inf without predictions), and
  // whether the plan was solved again with the retry weights (after failing
  // the object or the static check).
  PlanObjectGap object_gap;
  bool dynamic_retry = false;
  // The executed plan is the reverse escape (DynoJeppConfig::
  // reverse_escape_speed): braking would have met a predicted object.
  // reverse_escape_tried: the escape was solved (executed or not).
  bool reverse_escape = false;
  bool reverse_escape_tried = false;
  // The goal factor aimed at the carrot's bearing (MpcConfig::
  // turn_toward_goal_angle: the carrot was behind the robot).
  bool turn_toward_goal = false;
  Eigen::Vector3d local_goal = Eigen::Vector3d::Zero();
  bool goal_is_final = false;

  // Solver statistics. `solve` is the first stage (the joint solve, or the
  // estimation stage), `downstream_solve` the later stages summed (absent
  // for a single joint solve).
  SolveReport solve;
  std::optional<SolveReport> downstream_solve;
  // Every stage's own report, in order (one for a single joint solve).
  std::vector<SolveReport> stages;
  int iterations = 0;      // over both stages
  int rejected_steps = 0;  // over both stages
  double solve_seconds = 0.0;
  double step_seconds = 0.0;  // the whole Step
  // This frame's summary; with DynoJeppConfig::defer_marginalization, the
  // marginalisation fields are those of the deferred marginalisation this
  // Step ran first, if any.
  FrameSummary estimation;
  int num_prediction_factors = 0;
  int num_planning_factors = 0;
  int num_cooperative_factors = 0;
};

class DynoJeppSystem {
 public:
  // The Esdf (static map for the global planner, planning and prediction)
  // is not owned and must outlive the system. Throws std::invalid_argument
  // for invalid estimator options or a null esdf.
  DynoJeppSystem(const DynoJeppConfig& config, const Esdf* esdf);
  DynoJeppSystem(const DynoJeppSystem&) = delete;
  DynoJeppSystem& operator=(const DynoJeppSystem&) = delete;

  // Computes the global path from `start` to `goal` (x, y) once; the carrot
  // is taken on it at every step. Error if no path exists (Step then brakes).
  Status SetGoal(const Eigen::Vector2d& start, const Eigen::Vector3d& goal);

  StepResult Step(const StepInput& input);
  // With DynoJeppConfig::defer_marginalization: the marginalisation the last
  // Step left, if any; the summary gets its marginalisation fields. A no-op
  // if there is none or without the option.
  Status FinishPendingWork(FrameSummary* summary = nullptr);

  void set_cooperation_weight(double w) { config_.cooperation_weight = w; }
  // The joint solve's Ceres options from the next Step on (fault injection
  // caps the iterations, sim/fault_injection.h).
  void set_solver_options(const ceres::Solver::Options& options) {
    config_.solver = options;
  }
  const DynoJeppConfig& config() const { return config_; }
  const Estimator& estimator() const { return estimator_; }
  const std::vector<Eigen::Vector2d>& global_path() const { return path_; }

 private:
  struct PredictionState {
    SE3d L_e;
    std::map<int64_t, SE3d> motions;  // by frame
  };

  StepResult Brake(StepResult result,
                   const Eigen::Vector3d& pose,
                   const Eigen::Vector2d& velocity,
                   const std::string& reason);
  std::vector<PredictionAnchor> FindAnchors(int64_t k, const StepInput& input);
  void WarmStartHorizon(const Eigen::Vector3d& pose,
                        const Eigen::Vector2d& velocity);
  // One Ceres solve with only `variable_modules`' blocks variable;
  // max_rounds < 1: config_.max_rounds.
  // Whether the estimation blocks are solved alone first.
  bool StagedEstimation() const;
  // resolve: a re-solve of the planning stage (the plan-check retry, the
  // reverse escape), which keeps the solver's initial trust region radius.
  // objects_only: of the estimation blocks only the objects' (motions H,
  // dynamic points m) are variable, and the stage ends after
  // config_.object_refinement_steps accepted steps.
  SolveReport SolveStage(const std::vector<Module>& variable_modules,
                         int max_rounds = 0,
                         bool resolve = false,
                         bool objects_only = false);

  DynoJeppConfig config_;
  const Esdf* esdf_;
  DirectedSolver solver_;
  Estimator estimator_;
  GlobalPlanner global_planner_;
  std::vector<Eigen::Vector2d> path_;
  bool has_goal_ = false;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  std::string goal_error_ = "no goal set";
  double progress_ = 0.0;

  MpcHorizon horizon_;
  MpcHorizon previous_plan_;
  bool has_previous_plan_ = false;
  Eigen::Vector2d previous_acceleration_ = Eigen::Vector2d::Zero();
  double current_velocity_[2] = {0.0, 0.0};
  double current_acceleration_[2] = {0.0, 0.0};
  std::map<int64_t, PredictionState> previous_predictions_;
  TrackGate track_gate_;
  // The buffers of every SchurLmSolve of the steps (one solve at a time),
  // kept from frame to frame.
  std::unique_ptr<SchurLmWorkspace> schur_lm_workspace_ =
      std::make_unique<SchurLmWorkspace>();
};

}  // namespace dynojepp

#endif  // DYNOJEPP_PIPELINE_DYNOJEPP_SYSTEM_H_
