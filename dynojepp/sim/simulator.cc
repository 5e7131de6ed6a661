#include "dynojepp/sim/simulator.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/diff_drive.h"

namespace dynojepp {
namespace sim {
namespace {

// Independent RNG streams: one per noise source, derived from the seed.
enum Stream : std::uint32_t {
  kDepthStream = 1,
  kOdometryStream = 2,
  kGpsStream = 3
};

std::mt19937 MakeStream(std::uint32_t seed, std::uint32_t stream) {
  std::seed_seq seq{seed, stream, 0x64796e6fu /* "dyno" */};
  return std::mt19937(seq);
}

SE3d EgoPose(const PlanarPose& p) { return FromPlanar(p.x, p.y, p.theta); }

// Static clearances beyond this are not searched for (m).
constexpr double kClearanceSearch = 2.0;

}  // namespace

std::string ToString(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kRunning:
      return "running";
    case EpisodeStatus::kReachedGoal:
      return "reached_goal";
    case EpisodeStatus::kStaticCollision:
      return "static_collision";
    case EpisodeStatus::kObjectCollision:
      return "object_collision";
    case EpisodeStatus::kTimeout:
      return "timeout";
  }
  return "unknown";
}

Simulator::Simulator(const SimulatorConfig& config, const OccupancyGrid& map)
    : config_(config),
      map_(map),
      sensor_(config.camera,
              &map_,
              GenerateStaticLandmarks(map_, config.landmarks)),
      depth_rng_(MakeStream(config.seed, kDepthStream)),
      odometry_rng_(MakeStream(config.seed, kOdometryStream)),
      gps_rng_(MakeStream(config.seed, kGpsStream)),
      ego_pose_(config.ego_start) {
  int next_track_id = config.landmarks.first_track_id +
                      static_cast<int>(sensor_.landmarks().size());
  for (const ObjectSpec& spec : config_.objects) {
    agents_.emplace_back(spec, config_.avoidance);
    object_points_.push_back(ObjectBodyPoints(spec));
    object_first_track_id_.push_back(next_track_id);
    next_track_id += static_cast<int>(object_points_.back().size());
  }
  ego_pose_.theta = WrapAngle(ego_pose_.theta);
  RecordGroundTruth();
  UpdateClearances();
  if (DiscHitsOccupied(map_, ego_pose_.x, ego_pose_.y, config_.ego.radius)) {
    summary_.status = EpisodeStatus::kStaticCollision;
  }
  MeasureFrame(SE3d(), false);
}

std::vector<SensedObject> Simulator::SensedObjects() const {
  std::vector<SensedObject> out;
  for (size_t j = 0; j < agents_.size(); ++j) {
    SensedObject o;
    o.object_id = agents_[j].spec().id;
    o.T_world_object = ObjectPose(agents_[j].spec(), agents_[j].state().pose);
    o.radius = agents_[j].spec().radius;
    o.height = agents_[j].spec().height;
    o.points_object = &object_points_[j];
    o.first_track_id = object_first_track_id_[j];
    out.push_back(o);
  }
  return out;
}

Twist2 Simulator::ExecutedVelocity(const EgoCommand& command) {
  Twist2 t;
  if (!std::isfinite(command.linear) || !std::isfinite(command.angular)) {
    ++summary_.invalid_commands;
    return t;  // full stop
  }
  if (command.kind == EgoCommand::Kind::kVelocity) {
    t.v = command.linear;
    t.omega = command.angular;
  } else {
    t.v = ego_twist_.v + command.linear * config_.dt;
    t.omega = ego_twist_.omega + command.angular * config_.dt;
  }
  t.v = std::clamp(t.v, -config_.ego.max_speed, config_.ego.max_speed);
  t.omega =
      std::clamp(t.omega, -config_.ego.max_yaw_rate, config_.ego.max_yaw_rate);
  return t;
}

EpisodeStatus Simulator::Step(const EgoCommand& command) {
  if (summary_.status != EpisodeStatus::kRunning) return summary_.status;
  const double dt = config_.dt;
  const double t = k_ * dt;
  EgoView ego;
  ego.position = Eigen::Vector2d(ego_pose_.x, ego_pose_.y);
  ego.velocity = ego_twist_.v * Eigen::Vector2d(std::cos(ego_pose_.theta),
                                                std::sin(ego_pose_.theta));
  ego.radius = config_.ego.radius;
  std::vector<Twist2> object_commands;
  for (ObjectAgent& agent : agents_) {
    object_commands.push_back(agent.ComputeCommand(t, dt, ego, map_));
  }
  const Twist2 ego_command = ExecutedVelocity(command);
  const SE3d T_world_body_prev = EgoPose(ego_pose_);
  const PlanarPose ego_start = ego_pose_;
  std::vector<ObjectState> object_start;
  for (const ObjectAgent& agent : agents_)
    object_start.push_back(agent.state());

  // Collision checks at the substep instants; the last one is the full step.
  const int substeps = std::max(1, config_.substeps);
  double step_dt = dt;
  for (int i = 1; i <= substeps; ++i) {
    const double tau = dt * i / substeps;
    const PlanarPose ego_i = IntegrateDiffDrive(ego_start, ego_command, tau);
    if (DiscHitsOccupied(map_, ego_i.x, ego_i.y, config_.ego.radius)) {
      summary_.status = EpisodeStatus::kStaticCollision;
    }
    for (size_t j = 0; j < agents_.size(); ++j) {
      const PlanarPose o =
          IntegrateDiffDrive(object_start[j].pose, object_commands[j], tau);
      if (summary_.status == EpisodeStatus::kRunning &&
          DiscsOverlap(ego_i.x,
                       ego_i.y,
                       config_.ego.radius,
                       o.x,
                       o.y,
                       agents_[j].spec().radius)) {
        summary_.status = EpisodeStatus::kObjectCollision;
        summary_.colliding_object_id = agents_[j].spec().id;
      }
    }
    if (summary_.status != EpisodeStatus::kRunning) {
      step_dt = tau;
      break;
    }
  }
  ego_pose_ = IntegrateDiffDrive(ego_start, ego_command, step_dt);
  ego_twist_ = ego_command;
  for (size_t j = 0; j < agents_.size(); ++j) {
    agents_[j].Apply(object_commands[j], step_dt);
  }
  summary_.path_length +=
      std::hypot(ego_pose_.x - ego_start.x, ego_pose_.y - ego_start.y);
  ++k_;
  summary_.steps = k_;
  RecordGroundTruth();
  UpdateClearances();
  if (summary_.status == EpisodeStatus::kRunning &&
      std::hypot(ego_pose_.x - config_.ego_goal.x,
                 ego_pose_.y - config_.ego_goal.y) < config_.goal_tolerance) {
    summary_.status = EpisodeStatus::kReachedGoal;
  }
  if (summary_.status == EpisodeStatus::kRunning && k_ >= config_.max_steps) {
    summary_.status = EpisodeStatus::kTimeout;
  }
  MeasureFrame(T_world_body_prev, true);
  return summary_.status;
}

void Simulator::RecordGroundTruth() {
  GroundTruthFrame gt;
  gt.k = k_;
  gt.time = k_ * config_.dt;
  gt.T_world_body = EgoPose(ego_pose_);
  gt.ego_pose = ego_pose_;
  gt.ego_twist = ego_twist_;
  for (const ObjectAgent& agent : agents_) {
    ObjectGroundTruth o;
    o.object_id = agent.spec().id;
    o.pose = agent.state().pose;
    o.twist = agent.state().twist;
    o.T_world_object = ObjectPose(agent.spec(), o.pose);
    gt.objects.push_back(o);
  }
  ground_truth_.push_back(gt);
}

void Simulator::UpdateClearances() {
  const double r = config_.ego.radius;
  summary_.min_static_clearance = std::min(
      summary_.min_static_clearance,
      DistanceToOccupied(map_, ego_pose_.x, ego_pose_.y, kClearanceSearch + r) -
          r);
  for (const ObjectAgent& agent : agents_) {
    const double gap = std::hypot(ego_pose_.x - agent.state().pose.x,
                                  ego_pose_.y - agent.state().pose.y) -
                       r - agent.spec().radius;
    summary_.min_object_clearance =
        std::min(summary_.min_object_clearance, gap);
  }
}

void Simulator::MeasureFrame(const SE3d& T_world_body_prev, bool has_prev) {
  frame_ = Frame();
  frame_.k = k_;
  frame_.time = k_ * config_.dt;
  frame_.T_body_camera = config_.camera.T_body_camera;
  frame_.executed_velocity = ego_twist_;
  const SE3d T_world_body = EgoPose(ego_pose_);
  sensor_.Measure(T_world_body, SensedObjects(), &depth_rng_, &frame_);
  const PoseSensorParams& ps = config_.pose_sensors;
  if (has_prev) {
    frame_.odometry = MeasureOdometry(T_world_body_prev,
                                      T_world_body,
                                      ps.odometry_sigma_translation,
                                      ps.odometry_sigma_rotation,
                                      &odometry_rng_);
  }
  if (HasGlobalPose(k_, config_.dt, ps.gps_rate)) {
    frame_.global_pose = MeasureGlobalPose(
        T_world_body, ps.gps_sigma_position, ps.gps_sigma_yaw, &gps_rng_);
  }
}

}  // namespace sim
}  // namespace dynojepp
