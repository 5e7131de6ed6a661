#include "dynojepp/pipeline/sim_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_jacobians.h"

namespace dynojepp {
namespace {

Eigen::Matrix3d PointCovariance(const Eigen::Vector3d& p,
                                const SimAdapterOptions& o) {
  Eigen::Matrix3d cov =
      o.lateral_sigma * o.lateral_sigma * Eigen::Matrix3d::Identity();
  if (std::abs(p.z()) > 1e-6) {
    const Eigen::Vector3d u = p / p.z();
    cov += o.depth_sigma * o.depth_sigma * u * u.transpose();
  }
  return cov;
}

bool IsFinite(const OdometryMeasurement& m) {
  return m.T_prev_curr.translation().allFinite() &&
         m.T_prev_curr.rotation().coeffs().allFinite() &&
         m.covariance.allFinite();
}

}  // namespace

OdometryMeasurement ComposeOdometry(const OdometryMeasurement& a,
                                    const OdometryMeasurement& b) {
  // A Exp(da) B Exp(db) = A B Exp(Ad(B^{-1}) da) Exp(db).
  OdometryMeasurement out;
  out.T_prev_curr = a.T_prev_curr * b.T_prev_curr;
  const Matrix6d ad = SE3Adjoint(b.T_prev_curr.inverse());
  out.covariance = ad * a.covariance * ad.transpose() + b.covariance;
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose());
  return out;
}

void OdometryChain::AddRejected(
    const std::optional<OdometryMeasurement>& odometry,
    const Eigen::Vector2d& executed,
    double dt) {
  OdometryMeasurement step;
  if (odometry && IsFinite(*odometry)) {
    step = *odometry;
  } else {
    const Eigen::Vector2d v =
        executed.allFinite() ? executed : Eigen::Vector2d::Zero();
    const Eigen::Vector3d x = UnicyclePropagate(Eigen::Vector3d::Zero(), v, dt);
    step.T_prev_curr = FromPlanar(x[0], x[1], x[2]);
    const double st = fallback_sigma_translation * fallback_sigma_translation;
    const double sr = fallback_sigma_rotation * fallback_sigma_rotation;
    Vector6d d;
    d << st, st, st, sr, sr, sr;
    step.covariance = d.asDiagonal();
  }
  pending_ = pending_ ? ComposeOdometry(*pending_, step) : step;
}

std::optional<OdometryMeasurement> OdometryChain::Chain(
    const std::optional<OdometryMeasurement>& odometry) const {
  if (!pending_ || !odometry) return odometry;
  return ComposeOdometry(*pending_, *odometry);
}

StepInput StepInputFromSim(const sim::Frame& frame,
                           const SimAdapterOptions& options) {
  StepInput in;
  in.frame.frame = frame.k;
  in.velocity =
      Eigen::Vector2d(frame.executed_velocity.v, frame.executed_velocity.omega);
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
  c.mpc.velocity_max =
      Eigen::Vector2d(config.ego.max_speed, config.ego.max_yaw_rate);
  // Forward only (MpcConfig::velocity_min): the camera looks forward. A
  // caller may allow a small reverse speed r afterwards with
  // c.mpc.velocity_min[0] = -r.
  c.mpc.velocity_min = Eigen::Vector2d(0.0, -config.ego.max_yaw_rate);
  c.robot_radius = config.ego.radius;
  c.mpc.d_os = config.ego.radius + 0.05 + 0.5 * map_resolution;
  c.global_planner.robot_radius = config.ego.radius;
  c.lookahead = 0.8 * config.ego.max_speed * c.mpc.horizon * c.mpc.dt;
  c.estimator.T_body_camera = config.camera.T_body_camera;
  c.estimator.initial_pose = FromPlanar(
      config.ego_start.x, config.ego_start.y, config.ego_start.theta);
  // Object smoothing (Eq. 7, estimation and prediction alike): the
  // translation sigma of the change of the per-frame body-frame motion is
  // the largest change the simulator's objects can make, max_accel dt^2
  // (1 cm at 1 m/s^2, dt 0.1 s), instead of EstimatorOptions' generic 0.1 m.
  // Measured on exp03 (test/pipeline, 1 s ahead): median prediction error
  // 0.18 m with 0.1 m, 0.05 m with 1 cm (the velocity of the last two
  // motion estimates was barely smoothed). The rotation sigma is kept.
  double max_accel = 0.0;
  for (const sim::ObjectSpec& o : config.objects)
    max_accel = std::max(max_accel, o.max_accel);
  if (max_accel > 0.0) {
    const double s = std::max(max_accel * config.dt * config.dt, 1e-3);
    c.estimator.smoothing_covariance.topLeftCorner<3, 3>() =
        s * s * Eigen::Matrix3d::Identity();
    c.prediction.smoothing_covariance = c.estimator.smoothing_covariance;
  }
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
      Eigen::Vector3d(sim_config.ego_goal.x,
                      sim_config.ego_goal.y,
                      sim_config.ego_goal.theta));
  if (!s.ok())
    throw std::invalid_argument("DynoJeppController: " + s.message());
}

sim::EgoCommand DynoJeppController::Compute(const sim::Frame& frame) {
  StepInput input = StepInputFromSim(frame, adapter_);
  input.object_radii = object_radii_;
  const std::optional<OdometryMeasurement> own = input.frame.odometry;
  input.frame.odometry = odometry_chain_.Chain(own);
  StepResult result = system_->Step(input);
  const std::vector<int64_t>& frames = system_->estimator().Frames();
  if (!frames.empty() && frames.back() == frame.k) {
    odometry_chain_.Reset();  // accepted: the next odometry is from k
  } else if (!frames.empty()) {
    // Rejected after an accepted frame: the next frame's odometry must
    // chain from the last accepted one (before the first accepted frame
    // odometry is ignored, nothing to chain).
    odometry_chain_.AddRejected(own, input.velocity, system_->config().mpc.dt);
  }
  const sim::EgoCommand command = sim::EgoCommand::Acceleration(
      result.acceleration[0], result.acceleration[1]);
  if (!keep_all_) results_.clear();
  results_.push_back(std::move(result));
  return command;
}

}  // namespace dynojepp
