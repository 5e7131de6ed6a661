#include "dynojepp/planning/mpc_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "dynojepp/factors/acceleration_cost_factor.h"
#include "dynojepp/factors/constant_acceleration_factor.h"
#include "dynojepp/factors/dynamic_obstacle_factor.h"
#include "dynojepp/factors/goal_factor.h"
#include "dynojepp/factors/limit_factor.h"
#include "dynojepp/factors/static_obstacle_factor.h"
#include "dynojepp/factors/velocity_prior_factor.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {

AddFactorFn UndirectedAddFactor(ceres::Problem* problem) {
  return [problem](Module,
                   ceres::CostFunction* cost,
                   ceres::LossFunction* loss,
                   const std::vector<double*>& blocks) {
    return problem->AddResidualBlock(cost, loss, blocks);
  };
}

MpcFactors AddMpcHorizon(const MpcConfig& config,
                         const MpcTask& task,
                         const MpcCurrentBlocks& current,
                         MpcHorizon* horizon,
                         ceres::Problem* problem,
                         const AddFactorFn& add) {
  const int n = horizon->size();
  if (n < 1 || current.pose == nullptr || current.velocity == nullptr ||
      current.previous_acceleration == nullptr) {
    throw std::invalid_argument(
        "AddMpcHorizon: empty horizon or missing current-state block");
  }
  MpcFactors factors;
  auto push = [&](ceres::CostFunction* cost,
                  const std::vector<double*>& blocks) {
    factors.all.push_back(add(Module::kPlanning, cost, nullptr, blocks));
  };
  for (int i = 0; i < n; ++i) {
    problem->AddParameterBlock(horizon->poses[i].data(), 3);
    problem->AddParameterBlock(horizon->velocities[i].data(), 2);
    problem->AddParameterBlock(horizon->accelerations[i].data(), 2);
  }

  // Priors on the known v_k and a_{k-1}, at their current values.
  push(VelocityPriorFactor::Create(
           Eigen::Vector2d(current.velocity[0], current.velocity[1]),
           config.velocity_prior_sqrt_info),
       {current.velocity});
  push(VelocityPriorFactor::Create(
           Eigen::Vector2d(current.previous_acceleration[0],
                           current.previous_acceleration[1]),
           config.acceleration_prior_sqrt_info),
       {current.previous_acceleration});

  for (int i = 0; i < n; ++i) {
    double* x_next = horizon->poses[i].data();
    double* v_next = horizon->velocities[i].data();
    double* a = horizon->accelerations[i].data();
    double* v = i == 0 ? current.velocity : horizon->velocities[i - 1].data();
    double* a_prev = i == 0 ? current.previous_acceleration
                            : horizon->accelerations[i - 1].data();
    if (i == 0) {
      push(current.pose_is_se3 ? UnicycleMotionSE3Factor::Create(
                                     config.dt, config.motion_sqrt_info)
                               : UnicycleMotionFactor::Create(
                                     config.dt, config.motion_sqrt_info),
           {current.pose, x_next, v, v_next, a});
    } else {
      push(UnicycleMotionFactor::Create(config.dt, config.motion_sqrt_info),
           {horizon->poses[i - 1].data(), x_next, v, v_next, a});
    }
    ++factors.num_motion;
    push(LimitFactor::Create(
             config.velocity_min, config.velocity_max, config.limit_weight),
         {v_next});
    factors.velocity_limits.push_back(factors.all.back());
    push(LimitFactor::Create(config.acceleration_min,
                             config.acceleration_max,
                             config.limit_weight),
         {a});
    push(AccelerationCostFactor::Create(config.acceleration_cost_sqrt_info),
         {a});
    push(ConstantAccelerationFactor::Create(
             config.constant_acceleration_sqrt_info),
         {a_prev, a});
    if (task.esdf != nullptr) {
      push(StaticObstacleFactor::Create(
               task.esdf, config.d_os, config.static_obstacle_weight),
           {x_next});
      ++factors.num_static_obstacle;
    }
  }
  Eigen::Vector3d goal_sqrt_info = config.goal_sqrt_info;
  if (task.goal_heading_sqrt_info >= 0.0)
    goal_sqrt_info[2] = task.goal_heading_sqrt_info;
  push(GoalFactor::Create(task.local_goal, goal_sqrt_info),
       {horizon->poses[n - 1].data()});
  if (task.stop_at_goal) {
    push(VelocityPriorFactor::Create(Eigen::Vector2d::Zero(),
                                     config.terminal_velocity_sqrt_info),
         {horizon->velocities[n - 1].data()});
    if (config.final_approach_sqrt_info.squaredNorm() > 0.0) {
      for (int i = 0; i + 1 < n; ++i) {
        push(GoalFactor::Create(task.local_goal,
                                config.final_approach_sqrt_info),
             {horizon->poses[i].data()});
      }
    }
  }
  for (const PredictedObstacleBlocks& obstacle : task.obstacles) {
    const int m = std::min<int>(n, obstacle.motions.size());
    for (int i = 0; i < m; ++i) {
      push(DynamicObstacleFactor::Create(
               obstacle.L_e, obstacle.d_ros, config.dynamic_obstacle_weight),
           {horizon->poses[i].data(), obstacle.motions[i]});
      ++factors.num_dynamic_obstacle;
    }
  }
  return factors;
}

void RollOutConstantVelocity(const Eigen::Vector3d& pose,
                             const Eigen::Vector2d& velocity,
                             double dt,
                             MpcHorizon* horizon) {
  Eigen::Vector3d x = pose;
  for (int i = 0; i < horizon->size(); ++i) {
    x = UnicyclePropagate(x, velocity, dt);
    horizon->poses[i] = {x[0], x[1], x[2]};
    horizon->velocities[i] = {velocity[0], velocity[1]};
    horizon->accelerations[i] = {0.0, 0.0};
  }
}

void ShiftHorizon(const MpcHorizon& previous, double dt, MpcHorizon* horizon) {
  const int n = horizon->size();
  if (n < 1 || previous.size() != n) return;
  for (int i = 0; i + 1 < n; ++i) {
    horizon->poses[i] = previous.poses[i + 1];
    horizon->velocities[i] = previous.velocities[i + 1];
    horizon->accelerations[i] = previous.accelerations[i + 1];
  }
  const auto& last_pose = previous.poses[n - 1];
  const auto& last_v = previous.velocities[n - 1];
  const Eigen::Vector3d x_last = UnicyclePropagate(
      Eigen::Vector3d(last_pose[0], last_pose[1], last_pose[2]),
      Eigen::Vector2d(last_v[0], last_v[1]),
      dt);
  horizon->poses[n - 1] = {x_last[0], x_last[1], x_last[2]};
  horizon->velocities[n - 1] = last_v;
  horizon->accelerations[n - 1] = previous.accelerations[n - 1];
}

bool AimLocalGoal(const MpcConfig& config,
                  const Eigen::Vector3d& pose,
                  MpcTask* task) {
  const double angle = config.turn_toward_goal_angle;
  if (!(angle > 0.0 && angle < M_PI) || !pose.allFinite()) return false;
  const Eigen::Vector2d d = task->local_goal.head<2>() - pose.head<2>();
  if (!d.allFinite() ||
      d.norm() < std::max(config.turn_toward_goal_min_distance, 1e-9))
    return false;
  const double bearing = std::atan2(d.y(), d.x());
  if (std::abs(WrapAngle(bearing - pose[2])) <= angle) return false;
  task->local_goal[2] = bearing;
  task->goal_heading_sqrt_info = config.turn_heading_sqrt_info;
  return true;
}

double FootprintClearance(double radius, double resolution) {
  return radius + resolution * std::sqrt(0.5);
}

Eigen::Vector2d BrakingAcceleration(const MpcConfig& config,
                                    const Eigen::Vector2d& velocity) {
  Eigen::Vector2d a;
  for (int i = 0; i < 2; ++i) {
    a[i] = std::clamp(-velocity[i] / config.dt,
                      config.acceleration_min[i],
                      config.acceleration_max[i]);
  }
  return a;
}

const char* MpcStatusName(MpcStatus status) {
  switch (status) {
    case MpcStatus::kOk:
      return "ok";
    case MpcStatus::kInvalidInput:
      return "invalid input";
    case MpcStatus::kSolverFailed:
      return "solver failed";
    case MpcStatus::kCollision:
      return "collision";
  }
  return "unknown";
}

double MinClearanceAlong(const Esdf& esdf,
                         const Eigen::Vector3d& start,
                         const std::vector<Eigen::Vector3d>& poses,
                         double step) {
  double best = esdf.Sample(start.x(), start.y());
  Eigen::Vector2d prev = start.head<2>();
  for (const Eigen::Vector3d& pose : poses) {
    const Eigen::Vector2d p = pose.head<2>();
    const double len = (p - prev).norm();
    if (!std::isfinite(len)) return -std::numeric_limits<double>::infinity();
    // Capped so that a wild plan cannot stall the check; such a plan leaves
    // the map and reads negative anyway.
    const int samples =
        static_cast<int>(std::clamp(std::ceil(len / step), 1.0, 10000.0));
    for (int s = 1; s <= samples; ++s) {
      const Eigen::Vector2d q = prev + (p - prev) * (double(s) / samples);
      best = std::min(best, esdf.Sample(q.x(), q.y()));
    }
    prev = p;
  }
  return best;
}

PlanObjectGap MinObjectGap(const std::vector<Eigen::Vector3d>& plan,
                           const std::vector<PredictedDisc>& objects,
                           double robot_radius,
                           int max_steps) {
  PlanObjectGap best;
  for (size_t j = 0; j < objects.size(); ++j) {
    const PredictedDisc& o = objects[j];
    const size_t m = std::min<size_t>(
        {plan.size(), o.centres.size(), static_cast<size_t>(max_steps)});
    const double reach = robot_radius + o.radius;
    auto consider =
        [&](const Eigen::Vector2d& p, const Eigen::Vector2d& c, int step) {
          const double gap = (p - c).norm() - reach;
          // A non-finite plan or prediction counts as a collision.
          if (!std::isfinite(gap)) {
            best = {-std::numeric_limits<double>::infinity(),
                    step,
                    static_cast<int>(j)};
          } else if (gap < best.gap) {
            best = {gap, step, static_cast<int>(j)};
          }
        };
    for (size_t i = 0; i < m; ++i) {
      consider(plan[i].head<2>(), o.centres[i], static_cast<int>(i));
      if (i + 1 < m) {
        consider(0.5 * (plan[i].head<2>() + plan[i + 1].head<2>()),
                 0.5 * (o.centres[i] + o.centres[i + 1]),
                 static_cast<int>(i));
      }
    }
  }
  return best;
}

MpcPlanner::MpcPlanner(const MpcConfig& config, const Esdf* esdf)
    : config_(config), esdf_(esdf), previous_(config.horizon) {
  if (config_.horizon < 1 || !(config_.dt > 0.0)) {
    throw std::invalid_argument("MpcPlanner: horizon >= 1 and dt > 0 needed");
  }
}

MpcResult MpcPlanner::Plan(const Eigen::Vector3d& pose,
                           const Eigen::Vector2d& velocity,
                           const Eigen::Vector2d& previous_acceleration,
                           const Eigen::Vector3d& local_goal,
                           bool stop_at_goal,
                           const std::vector<PredictedObstacle>& obstacles) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = config_.horizon;
  MpcResult result;

  // Braking: the command and its roll-out, for every failure.
  auto brake = [&](MpcStatus status, const std::string& reason) {
    has_previous_ = false;
    result.status = status;
    result.reason = reason;
    result.poses.clear();
    result.velocities.clear();
    result.accelerations.clear();
    if (!velocity.allFinite()) {
      result.acceleration.setZero();
      result.velocity.setZero();
      return result;
    }
    Eigen::Vector2d v = velocity;
    Eigen::Vector3d x = pose;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d a = BrakingAcceleration(config_, v);
      if (i == 0) result.acceleration = a;
      v += a * config_.dt;
      if (i == 0) result.velocity = v;
      if (x.allFinite()) x = UnicyclePropagate(x, v, config_.dt);
      result.poses.push_back(x);
      result.velocities.push_back(v);
      result.accelerations.push_back(a);
    }
    if (esdf_ != nullptr && pose.allFinite()) {
      result.min_clearance = MinClearanceAlong(
          *esdf_, pose, result.poses, esdf_->resolution() / 2);
    }
    result.solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    return result;
  };

  if (!pose.allFinite() || !velocity.allFinite() ||
      !previous_acceleration.allFinite() || !local_goal.allFinite()) {
    return brake(MpcStatus::kInvalidInput,
                 "non-finite current state or local goal");
  }
  for (const PredictedObstacle& o : obstacles) {
    for (const SE3d& H : o.motions) {
      if (!H.translation().allFinite() || !H.rotation().coeffs().allFinite()) {
        return brake(MpcStatus::kInvalidInput,
                     "non-finite predicted obstacle motion");
      }
    }
  }

  // Initial guess: the previous plan shifted by one step, or a roll-out.
  MpcHorizon horizon(n);
  const bool warm =
      has_previous_ &&
      (Eigen::Vector2d(previous_.poses[0][0], previous_.poses[0][1]) -
       pose.head<2>())
              .norm() <= config_.warm_start_max_offset;
  if (warm) {
    ShiftHorizon(previous_, config_.dt, &horizon);
  } else {
    RollOutConstantVelocity(pose, velocity, config_.dt, &horizon);
  }
  result.warm_started = warm;

  // The standalone problem: current state held constant, factors undirected.
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  double x_k[3] = {pose[0], pose[1], pose[2]};
  double v_k[2] = {velocity[0], velocity[1]};
  double a_prev[2] = {previous_acceleration[0], previous_acceleration[1]};
  problem.AddParameterBlock(x_k, 3);
  problem.AddParameterBlock(v_k, 2);
  problem.AddParameterBlock(a_prev, 2);
  MpcTask task;
  task.esdf = esdf_;
  task.local_goal = local_goal;
  task.stop_at_goal = stop_at_goal;
  AimLocalGoal(config_, pose, &task);
  std::vector<std::vector<std::array<double, 7>>> motion_storage;
  motion_storage.reserve(obstacles.size());
  for (const PredictedObstacle& o : obstacles) {
    motion_storage.emplace_back(o.motions.size());
    PredictedObstacleBlocks blocks;
    blocks.L_e = o.L_e;
    blocks.d_ros = o.d_ros;
    for (size_t i = 0; i < o.motions.size(); ++i) {
      o.motions[i].ToArray(motion_storage.back()[i].data());
      double* block = motion_storage.back()[i].data();
      problem.AddParameterBlock(block, kPoseSize, SharedSE3Manifold());
      blocks.motions.push_back(block);
    }
    task.obstacles.push_back(std::move(blocks));
  }
  AddMpcHorizon(config_,
                task,
                {x_k, false, v_k, a_prev},
                &horizon,
                &problem,
                UndirectedAddFactor(&problem));
  problem.SetParameterBlockConstant(x_k);
  problem.SetParameterBlockConstant(v_k);
  problem.SetParameterBlockConstant(a_prev);
  for (const auto& o : task.obstacles) {
    for (double* block : o.motions) problem.SetParameterBlockConstant(block);
  }

  ceres::Solver::Options options;
  options.linear_solver_type = config_.linear_solver;
  options.max_num_iterations = config_.max_iterations;
  options.function_tolerance = config_.function_tolerance;
  options.gradient_tolerance = config_.gradient_tolerance;
  options.parameter_tolerance = config_.parameter_tolerance;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.iterations = static_cast<int>(summary.iterations.size());

  bool finite = true;
  for (int i = 0; i < n; ++i) {
    for (double v : horizon.poses[i]) finite = finite && std::isfinite(v);
    for (double v : horizon.velocities[i]) finite = finite && std::isfinite(v);
    for (double v : horizon.accelerations[i]) {
      finite = finite && std::isfinite(v);
    }
  }
  if (!summary.IsSolutionUsable() || !finite) {
    return brake(
        MpcStatus::kSolverFailed,
        "Ceres: " + summary.message + (finite ? "" : " (non-finite plan)"));
  }

  result.poses.resize(n);
  result.velocities.resize(n);
  result.accelerations.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& p = horizon.poses[i];
    result.poses[i] = Eigen::Vector3d(p[0], p[1], p[2]);
    result.velocities[i] =
        Eigen::Vector2d(horizon.velocities[i][0], horizon.velocities[i][1]);
    result.accelerations[i] = Eigen::Vector2d(horizon.accelerations[i][0],
                                              horizon.accelerations[i][1]);
  }
  if (esdf_ != nullptr) {
    result.min_clearance =
        MinClearanceAlong(*esdf_, pose, result.poses, esdf_->resolution() / 2);
    if (result.min_clearance < config_.collision_clearance) {
      std::ostringstream s;
      s << "plan collides: clearance " << result.min_clearance << " m < "
        << config_.collision_clearance << " m";
      return brake(MpcStatus::kCollision, s.str());
    }
  } else {
    result.min_clearance = std::numeric_limits<double>::infinity();
  }

  // The command, clamped to the limits (the limit factors are soft): the
  // velocity it reaches is kept inside the velocity limits where the
  // acceleration limits allow, and v_{k+1} = v_k + a_k dt holds exactly.
  for (int i = 0; i < 2; ++i) {
    const double a = std::clamp(result.accelerations[0][i],
                                config_.acceleration_min[i],
                                config_.acceleration_max[i]);
    const double v_next = std::clamp(velocity[i] + a * config_.dt,
                                     config_.velocity_min[i],
                                     config_.velocity_max[i]);
    result.acceleration[i] = std::clamp((v_next - velocity[i]) / config_.dt,
                                        config_.acceleration_min[i],
                                        config_.acceleration_max[i]);
    result.velocity[i] = velocity[i] + result.acceleration[i] * config_.dt;
  }
  result.status = MpcStatus::kOk;
  previous_ = horizon;
  has_previous_ = true;
  result.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return result;
}

}  // namespace dynojepp
