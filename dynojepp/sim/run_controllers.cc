#include "dynojepp/sim/run_controllers.h"

#include <chrono>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {

FrameInput ToEstimatorInput(const Frame& frame,
                            double depth_sigma,
                            double floor_sigma) {
  FrameInput input;
  input.frame = frame.k;
  const auto point_covariance = [&](const Eigen::Vector3d& p) {
    // The depth z moves the point along its ray p / z.
    const Eigen::Vector3d u = p / std::max(p.z(), 1e-6);
    return Eigen::Matrix3d(depth_sigma * depth_sigma * u * u.transpose() +
                           floor_sigma * floor_sigma *
                               Eigen::Matrix3d::Identity());
  };
  for (const StaticPointMeasurement& m : frame.static_points) {
    PointObservation o;
    o.track_id = m.track_id;
    o.object_id = kStaticObject;
    o.p_camera = m.p_camera;
    o.covariance = point_covariance(m.p_camera);
    input.points.push_back(o);
  }
  for (const ObjectPointMeasurement& m : frame.object_points) {
    PointObservation o;
    o.track_id = m.track_id;
    o.object_id = m.object_id;
    o.p_camera = m.p_camera;
    o.covariance = point_covariance(m.p_camera);
    input.points.push_back(o);
  }
  if (frame.odometry) {
    ::dynojepp::OdometryMeasurement odometry;
    odometry.T_prev_curr = frame.odometry->T_prev_curr;
    const double st = std::max(frame.odometry->sigma_translation, 1e-4);
    const double sr = std::max(frame.odometry->sigma_rotation, 1e-5);
    Vector6d d;
    d << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
    odometry.covariance = d.asDiagonal();
    input.odometry = odometry;
  }
  if (frame.global_pose) {
    ::dynojepp::GlobalPoseMeasurement gps;
    gps.p_world = frame.global_pose->p_world;
    const double sp = std::max(frame.global_pose->sigma_position, 1e-4);
    gps.position_covariance = sp * sp * Eigen::Matrix3d::Identity();
    gps.has_yaw = true;
    gps.yaw = frame.global_pose->yaw;
    gps.yaw_sigma = std::max(frame.global_pose->sigma_yaw, 1e-4);
    input.global_pose = gps;
  }
  return input;
}

EstimatorOptions EstimatorOptionsFor(const SimulatorConfig& config) {
  EstimatorOptions options;
  options.T_body_camera = config.camera.T_body_camera;
  options.initial_pose = FromPlanar(
      config.ego_start.x, config.ego_start.y, config.ego_start.theta);
  return options;
}

void FillEstimationTelemetry(const Estimator& estimator,
                             int64_t frame,
                             StepTelemetry* t) {
  t->T_world_body.reset();
  t->object_poses.clear();
  t->object_trajectories.clear();
  t->object_motions.clear();
  if (auto pose = estimator.Pose(frame); pose.ok()) t->T_world_body = *pose;
  t->ego_trajectory = estimator.Trajectory();
  for (int64_t object : estimator.Objects()) {
    if (auto L = estimator.ObjectPose(object, frame); L.ok()) {
      t->object_poses[object] = *L;
    }
    std::map<int64_t, SE3d>& trajectory = t->object_trajectories[object];
    for (int64_t j : estimator.ObjectFrames(object)) {
      if (auto L = estimator.ObjectPose(object, j); L.ok()) trajectory[j] = *L;
    }
    t->object_motions[object] = estimator.FrameToFrameMotions(object);
  }
}

EstimatingRouteController::EstimatingRouteController(
    const Simulator* simulator,
    const std::vector<Waypoint>& route,
    double speed)
    : route_(simulator, route, speed),
      estimator_(EstimatorOptionsFor(simulator->config())),
      depth_sigma_(simulator->config().camera.depth_sigma) {
  for (const Waypoint& w : route) route_points_.emplace_back(w.x, w.y);
}

EgoCommand EstimatingRouteController::Compute(const Frame& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  FrameSummary summary;
  const Status status =
      estimator_.AddFrame(ToEstimatorInput(frame, depth_sigma_), &summary);
  telemetry_.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  telemetry_.iterations = summary.iterations;
  telemetry_.status = status.ok() ? "ok" : "estimator: " + status.message();
  FillEstimationTelemetry(estimator_, frame.k, &telemetry_);
  telemetry_.global_path = route_points_;
  return route_.Compute(frame);
}

std::vector<std::string> ControllerNames() { return {"route"}; }

std::unique_ptr<ReportingController> MakeController(const std::string& name,
                                                    const Simulator* simulator,
                                                    const Scenario& scenario,
                                                    double cooperation_weight,
                                                    std::string* error) {
  (void)cooperation_weight;
  if (name == "route") {
    return std::make_unique<EstimatingRouteController>(
        simulator, ScenarioRoute(scenario), 0.7);
  }
  *error = "unknown controller '" + name + "' (known:";
  for (const std::string& n : ControllerNames()) *error += " " + n;
  *error += ")";
  return nullptr;
}

}  // namespace sim
}  // namespace dynojepp
