// Factor-graph MPC of the planning module (paper Sec. V-D to V-F).
//
// Variables over a horizon of N steps (defaults N = 30, dt = 0.1 s, Sec. VII):
// planned poses x_{k+1..k+N} [3] (planar, geometry/se2.h), velocities
// v_{k+1..k+N} = (v, w) [2] and accelerations a_{k..k+N-1} = (a_v, a_w) [2].
// Known blocks, owned by the caller: the current pose X_k (planar [3] or the
// estimated SE(3) pose [7]), the current velocity v_k and the previously
// applied acceleration a_{k-1}.
//
// Factors (factors/*.h):
//   priors          v_k, a_{k-1}  (anchored at their values when built)
//   motion model    (x_i, x_{i+1}, v_i, v_{i+1}, a_i), i = k..k+N-1  (Eq. 8)
//   limits          on every v_{k+1..k+N} and a_{k..k+N-1}
//   acceleration    r = a_i, every a
//   constant accel. r = a_i - a_{i-1}, i = k..k+N-1 (the first touches a_{k-1})
//   goal            on x_{k+N}, toward the local goal (carrot)
//   terminal stop   when the carrot is the final goal: prior v_{k+N} = 0 and
//                   a (weaker) goal factor on every planned pose
//   static obstacle on every x_{k+1..k+N} (Eq. 10)
//   dynamic obstacle between x_{k+i} and each predicted H_{k+i} (Eq. 11)
// Every factor is owned by Module::kPlanning and enters the problem through
// an AddFactorFn, so that the flow policy of the joint DynoJEPP problem can
// make the ones touching estimated / predicted blocks directed.
//
// AddMpcHorizon builds the horizon into any problem; MpcPlanner is the
// standalone planner (its own problem, current state held constant, factors
// added undirected), with warm starting, solving and the safety fallback.
#ifndef DYNOJEPP_PLANNING_MPC_PLANNER_H_
#define DYNOJEPP_PLANNING_MPC_PLANNER_H_

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/problem.h"
#include "ceres/solver.h"
#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/graph/module.h"
#include "dynojepp/map/esdf.h"

namespace dynojepp {

// Every weight is a square-root information (1 / sigma) applied inside the
// residual; every limit is inclusive. Units: m, rad, s.
struct MpcConfig {
  int horizon = 30;  // N (paper Sec. VII)
  double dt = 0.1;   // s (paper Sec. VII)

  // Limits (limit factors, and the clamp of the final command). Forward
  // only by default (v >= 0; turning in place, v = 0, is allowed): the
  // robot's camera looks forward, and a plan that reverses drives blind.
  // With a reverse allowance (velocity_min[0] < 0) a 3 s horizon prefers
  // reversing over turning around: measured on exp01_static_boxes with
  // velocity_min[0] = -0.3, the robot reversed at 0.3 m/s for all 500
  // steps and timed out. A small allowance is still possible (e.g. -0.1 to
  // back out of a dead end); the command is clamped to it.
  Eigen::Vector2d velocity_min{0.0, -1.5};  // v (m/s), w (rad/s)
  Eigen::Vector2d velocity_max{1.0, 1.5};
  Eigen::Vector2d acceleration_min{-1.0, -3.0};  // m/s^2, rad/s^2
  Eigen::Vector2d acceleration_max{1.0, 3.0};
  double limit_weight = 100.0;

  // Motion model rows: pose (x, y, theta) then velocity (v, w). Large: the
  // model is a near-hard constraint (sigma 1 cm / 0.01 rad).
  Vector5d motion_sqrt_info = Vector5d::Constant(100.0);
  Eigen::Vector2d acceleration_cost_sqrt_info{0.3, 0.3};
  Eigen::Vector2d constant_acceleration_sqrt_info{1.0, 1.0};
  // Goal on x_{k+N}: position in the goal frame, then heading (small: the
  // carrot's heading is only the path direction).
  Eigen::Vector3d goal_sqrt_info{2.0, 2.0, 0.2};
  // When the carrot is the final goal: a prior v_{k+N} = 0, and a goal
  // factor with these weights on every planned pose. With the goal on
  // x_{k+N} alone, the receding horizon keeps the arrival N steps ahead and
  // the robot creeps toward the goal (measured: N = 60 took 687 steps, N = 10
  // did not arrive within 0.1 m in 1500 steps on the warehouse benchmark).
  Eigen::Vector2d terminal_velocity_sqrt_info{2.0, 2.0};
  Eigen::Vector3d final_approach_sqrt_info{0.5, 0.5, 0.0};
  // Priors that fix the known v_k and a_{k-1} (paper Sec. V-D).
  Eigen::Vector2d velocity_prior_sqrt_info{1000.0, 1000.0};
  Eigen::Vector2d acceleration_prior_sqrt_info{1000.0, 1000.0};

  // Static obstacle hinge: robot radius 0.25 + 0.075 safety + half a 0.05 m
  // cell (the ESDF is a cell-centre distance, map/esdf.h).
  double d_os = 0.35;
  double static_obstacle_weight = 30.0;
  double dynamic_obstacle_weight = 30.0;

  // Solver (Levenberg-Marquardt).
  int max_iterations = 100;
  ceres::LinearSolverType linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  double function_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;

  // A plan collides if the ESDF along it (poses and the segments between
  // them, sampled every resolution / 2) falls below this (m). 0: the
  // robot's centre enters an obstacle cell boundary; the robot radius makes
  // it a footprint check.
  double collision_clearance = 0.0;
  // Turning toward a goal behind the robot. With v >= 0 and the plan at
  // v = 0 (stopped), the planned positions do not depend on the headings:
  // the goal's position residual has no gradient w.r.t. turning, and the
  // only pull to turn is the goal's heading term (goal_sqrt_info[2], the
  // path direction or the final heading). Measured in the randomised sweep
  // (session 3): stopped robots facing away from the carrot turned at
  // 0.1-0.2 rad/s and timed out (5 of 7 timeouts). When the carrot's
  // bearing from the robot is more than turn_toward_goal_angle (rad) off
  // the robot's heading, the goal factor's heading is that bearing, weighted
  // turn_heading_sqrt_info (AimLocalGoal). <= 0 or >= pi: off. Not for a
  // carrot closer than turn_toward_goal_min_distance (m): a robot that
  // stops a few cm past its final goal would otherwise turn around for
  // them (measured: MpcForwardOnlyTest's goal behind, final heading error
  // 2.0 rad; the free-space run took 217 instead of < 160 steps).
  double turn_toward_goal_angle = 1.5707963267948966;  // pi / 2
  double turn_toward_goal_min_distance = 0.3;
  double turn_heading_sqrt_info = 2.0;
  // Warm start only if the current pose is this close (m) to the previous
  // plan's first pose; otherwise start from a constant-velocity roll-out.
  double warm_start_max_offset = 0.5;
};

// The horizon's blocks, x_{k+1..k+N}, v_{k+1..k+N}, a_{k..k+N-1}. Sized once,
// so block addresses stay valid while the problem uses them.
struct MpcHorizon {
  explicit MpcHorizon(int n = 0) : poses(n), velocities(n), accelerations(n) {}
  int size() const { return static_cast<int>(poses.size()); }
  std::vector<std::array<double, 3>> poses;
  std::vector<std::array<double, 2>> velocities;
  std::vector<std::array<double, 2>> accelerations;
};

// The known blocks of step k, owned by the caller, who has already added
// them to the problem (an SE(3) pose with its manifold).
struct MpcCurrentBlocks {
  double* pose = nullptr;  // X_k: planar [3], or SE(3) [7] if pose_is_se3
  bool pose_is_se3 = false;
  double* velocity = nullptr;               // v_k [2]
  double* previous_acceleration = nullptr;  // a_{k-1} [2]
};

// A predicted object: motion blocks H_{k+1}, H_{k+2}, ... [7] (at most N,
// aligned with x_{k+1}, x_{k+2}, ...), its embedded frame L_e and the
// clearance d_ros = robot radius + object radius + safety offset.
struct PredictedObstacleBlocks {
  std::vector<double*> motions;
  SE3d L_e;
  double d_ros = 1.0;
};

struct MpcTask {
  const Esdf* esdf = nullptr;           // static map; null: no static obstacles
  Eigen::Vector3d local_goal{0, 0, 0};  // carrot (x, y, heading)
  bool stop_at_goal = false;            // add the terminal velocity prior
  // The goal factor's heading weight; < 0: config.goal_sqrt_info[2]
  // (AimLocalGoal sets it when the robot turns toward the goal).
  double goal_heading_sqrt_info = -1.0;
  std::vector<PredictedObstacleBlocks> obstacles;
};

// What AddMpcHorizon added, for callers that remove or inspect factors.
struct MpcFactors {
  std::vector<ceres::ResidualBlockId> all;
  // The velocity limit factors, v_{k+1..k+N} (a caller may replace them,
  // e.g. to allow reversing: DynoJeppConfig::reverse_escape_speed).
  std::vector<ceres::ResidualBlockId> velocity_limits;
  int num_motion = 0;
  int num_static_obstacle = 0;
  int num_dynamic_obstacle = 0;
};

// Adds the horizon's parameter blocks and all its factors (through add) to
// problem. The horizon must hold the initial guess and outlive the problem's
// use of it; so must the Esdf.
MpcFactors AddMpcHorizon(const MpcConfig& config,
                         const MpcTask& task,
                         const MpcCurrentBlocks& current,
                         MpcHorizon* horizon,
                         ceres::Problem* problem,
                         const AddFactorFn& add);

// An AddFactorFn that adds every factor as an ordinary (undirected) one.
AddFactorFn UndirectedAddFactor(ceres::Problem* problem);

// Fills horizon with the constant-velocity roll-out from (pose, velocity):
// a = 0, v = velocity, poses by Eq. 8.
void RollOutConstantVelocity(const Eigen::Vector3d& pose,
                             const Eigen::Vector2d& velocity,
                             double dt,
                             MpcHorizon* horizon);

// The receding-horizon warm start: `previous` (the plan of step k-1) shifted
// one step, x_{k+1..k+N-1} <- x_{k+2..k+N} (likewise v and a), the last
// pose propagated by Eq. 8 with the last velocity, the last velocity and
// acceleration repeated. Writes into horizon's existing arrays (their
// addresses may be parameter blocks); both must have the same size >= 1.
void ShiftHorizon(const MpcHorizon& previous, double dt, MpcHorizon* horizon);

// The turn toward a goal behind the robot (MpcConfig::turn_toward_goal_angle):
// if the bearing of task->local_goal from `pose` is more than that angle
// off pose's heading (and the goal is at least turn_toward_goal_min_distance
// away), the goal's heading
// becomes the bearing and task->goal_heading_sqrt_info
// config.turn_heading_sqrt_info. Returns whether it did.
bool AimLocalGoal(const MpcConfig& config,
                  const Eigen::Vector3d& pose,
                  MpcTask* task);

// The braking command: per component a = clamp(-v / dt, a_min, a_max).
Eigen::Vector2d BrakingAcceleration(const MpcConfig& config,
                                    const Eigen::Vector2d& velocity);

enum class MpcStatus {
  kOk = 0,
  kInvalidInput,  // non-finite state or goal: no solve, zero command
  kSolverFailed,  // Ceres failed or returned non-finite values: brake
  kCollision,     // the optimised plan enters an obstacle: brake
};
const char* MpcStatusName(MpcStatus status);

// A predicted object for the standalone planner (values, not blocks).
struct PredictedObstacle {
  std::vector<SE3d> motions;  // H_{k+1}, H_{k+2}, ...
  SE3d L_e;
  double d_ros = 1.0;
};

struct MpcResult {
  MpcStatus status = MpcStatus::kInvalidInput;
  std::string reason;  // empty when kOk
  bool ok() const { return status == MpcStatus::kOk; }

  // The command for step k: a_k, and v_{k+1} = v_k + a_k dt, clamped to the
  // limits. On failure, the braking command.
  Eigen::Vector2d acceleration = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();

  // The optimised plan (on failure the braking roll-out), N entries each.
  std::vector<Eigen::Vector3d> poses;
  std::vector<Eigen::Vector2d> velocities;
  std::vector<Eigen::Vector2d> accelerations;
  double min_clearance = 0.0;  // along the returned plan (m)

  int iterations = 0;
  double solve_seconds = 0.0;
  bool warm_started = false;
};

class MpcPlanner {
 public:
  // The Esdf (may be null: no static obstacles) must outlive the planner.
  MpcPlanner(const MpcConfig& config, const Esdf* esdf);

  // One MPC step from the current state. stop_at_goal: the local goal is the
  // final goal (adds the terminal velocity prior).
  MpcResult Plan(const Eigen::Vector3d& pose,
                 const Eigen::Vector2d& velocity,
                 const Eigen::Vector2d& previous_acceleration,
                 const Eigen::Vector3d& local_goal,
                 bool stop_at_goal = false,
                 const std::vector<PredictedObstacle>& obstacles = {});

  // Forgets the previous plan (the next Plan starts cold).
  void Reset() { has_previous_ = false; }

  const MpcConfig& config() const { return config_; }

 private:
  MpcConfig config_;
  const Esdf* esdf_;
  MpcHorizon previous_;
  bool has_previous_ = false;
};

// The smallest ESDF value along the poses (from `start` through `poses`),
// sampled every `step` metres along the straight segments between them.
double MinClearanceAlong(const Esdf& esdf,
                         const Eigen::Vector3d& start,
                         const std::vector<Eigen::Vector3d>& poses,
                         double step);

// The smallest ESDF value (m) along a path that keeps a disc of `radius`
// off every occupied cell: the ESDF is the distance to the nearest occupied
// cell's centre (map/esdf.h), and a cell's square reaches resolution / sqrt(2)
// closer than its centre. A plan whose MinClearanceAlong is below this may
// bring the footprint into an occupied cell.
double FootprintClearance(double radius, double resolution);

// A predicted object for the plan check: its centre (x, y) at the plan's
// times k+1, k+2, ... and its radius.
struct PredictedDisc {
  std::vector<Eigen::Vector2d> centres;
  double radius = 0.0;
};

struct PlanObjectGap {
  // Surface-to-surface distance (m): |p_robot - c| - robot_radius - radius.
  double gap = std::numeric_limits<double>::infinity();
  int step = -1;    // i of x_{k+1+i} (the earlier end of a halfway sample)
  int object = -1;  // index into the objects
};

// The smallest gap between the planned poses and the predicted objects,
// over the plan times k+1+i, i < max_steps (and < both sequences' lengths),
// and halfway between consecutive times (robot and object positions
// linearly interpolated). A gap below zero means the plan drives into the
// predicted object.
PlanObjectGap MinObjectGap(const std::vector<Eigen::Vector3d>& plan,
                           const std::vector<PredictedDisc>& objects,
                           double robot_radius,
                           int max_steps = std::numeric_limits<int>::max());

}  // namespace dynojepp

#endif  // DYNOJEPP_PLANNING_MPC_PLANNER_H_
