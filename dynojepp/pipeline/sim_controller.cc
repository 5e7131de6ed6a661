#include "dynojepp/pipeline/sim_controller.h"

#include <cmath>
#include <stdexcept>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace {

Eigen::Matrix3d PointCovariance(const Eigen::Vector3d& p,
                                const SimAdapterOptions& o) {
  Eigen::Matrix3d cov = o.lateral_sigma * o.lateral_sigma *
                        Eigen::Matrix3d::Identity();
  if (std::abs(p.z()) > 1e-6) {
    const Eigen::Vector3d u = p / p.z();
    cov += o.depth_sigma * o.depth_sigma * u * u.transpose();
  }
  return cov;
}

}  // namespace

StepInput StepInputFromSim(const sim::Frame& frame,
                           const SimAdapterOptions& options) {
  StepInput in;
  in.frame.frame = frame.k;
  in.velocity = Eigen::Vector2d(frame.executed_velocity.v,
                                frame.executed_velocity.omega);
  if (frame.odometry) {
    OdometryMeasurement odo;
    odo.T_prev_curr = frame.odometry->T_prev_curr;
    const double st = std::max(frame.odometry->sigma_translation, 1e-4);
    const double sr = std::max(frame.odometry->sigma_rotation, 1e-5);
    Vector6d d;
    d << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
    odo.covariance = d.asDiagonal();
    in.frame.odometry = odo;
  }
  if (options.use_gps && frame.global_pose) {
    GlobalPoseMeasurement g;
    const double s = std::max(frame.global_pose->sigma_position, 1e-3);
    g.p_world = frame.global_pose->p_world;
    g.position_covariance = s * s * Eigen::Matrix3d::Identity();
    g.has_yaw = true;
    g.yaw = frame.global_pose->yaw;
    g.yaw_sigma = std::max(frame.global_pose->sigma_yaw, 1e-4);
    in.frame.global_pose = g;
  }
  in.frame.points.reserve(frame.static_points.size() +
                          frame.object_points.size());
  for (const sim::StaticPointMeasurement& m : frame.static_points) {
    PointObservation p;
    p.track_id = m.track_id;
    p.object_id = kStaticObject;
    p.p_camera = m.p_camera;
    p.covariance = PointCovariance(m.p_camera, options);
    in.frame.points.push_back(p);
  }
  for (const sim::ObjectPointMeasurement& m : frame.object_points) {
    PointObservation p;
    p.track_id = m.track_id;
    p.object_id = m.object_id;
    p.p_camera = m.p_camera;
    p.covariance = PointCovariance(m.p_camera, options);
    in.frame.points.push_back(p);
  }
  return in;
}

DynoJeppConfig SimDynoJeppConfig(const sim::SimulatorConfig& config,
                                 double map_resolution,
                                 FlowConfig flow) {
  DynoJeppConfig c;
  c.flow = flow;
  c.mpc.dt = config.dt;
  c.mpc.velocity_max = Eigen::Vector2d(config.ego.max_speed,
                                       config.ego.max_yaw_rate);
  c.mpc.velocity_min = Eigen::Vector2d(-0.3, -config.ego.max_yaw_rate);
  c.robot_radius = config.ego.radius;
  c.mpc.d_os = config.ego.radius + 0.05 + 0.5 * map_resolution;
  c.global_planner.robot_radius = config.ego.radius;
  c.lookahead = 0.8 * config.ego.max_speed * c.mpc.horizon * c.mpc.dt;
  c.estimator.T_body_camera = config.camera.T_body_camera;
  c.estimator.initial_pose = FromPlanar(
      config.ego_start.x, config.ego_start.y, config.ego_start.theta);
  return c;
}

DynoJeppController::DynoJeppController(const DynoJeppConfig& config,
                                       const sim::SimulatorConfig& sim_config,
                                       const Esdf* esdf,
                                       const SimAdapterOptions& adapter)
    : system_(std::make_unique<DynoJeppSystem>(config, esdf)),
      adapter_(adapter) {
  adapter_.depth_sigma = sim_config.camera.depth_sigma;
  for (const sim::ObjectSpec& o : sim_config.objects)
    object_radii_[o.id] = o.radius;
  const Status s = system_->SetGoal(
      Eigen::Vector2d(sim_config.ego_start.x, sim_config.ego_start.y),
      Eigen::Vector3d(
          sim_config.ego_goal.x, sim_config.ego_goal.y, sim_config.ego_goal.theta));
  if (!s.ok()) throw std::invalid_argument("DynoJeppController: " + s.message());
}

sim::EgoCommand DynoJeppController::Compute(const sim::Frame& frame) {
  StepInput input = StepInputFromSim(frame, adapter_);
  input.object_radii = object_radii_;
  StepResult result = system_->Step(input);
  const sim::EgoCommand command = sim::EgoCommand::Acceleration(
      result.acceleration[0], result.acceleration[1]);
  if (!keep_all_) results_.clear();
  results_.push_back(std::move(result));
  return command;
}

}  // namespace dynojepp
