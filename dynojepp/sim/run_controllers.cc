#include "dynojepp/sim/run_controllers.h"

#include <chrono>
#include <stdexcept>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/sim/fault_injection.h"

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

DynoJeppRunController::DynoJeppRunController(const Simulator* simulator,
                                             FlowConfig flow,
                                             double cooperation_weight)
    : esdf_(simulator->map()),
      controller_(
          [&] {
            DynoJeppConfig config = SimDynoJeppConfig(
                simulator->config(), simulator->map().resolution, flow);
            config.cooperation_weight = cooperation_weight;
            return config;
          }(),
          simulator->config(),
          &esdf_,
          [&] {
            SimAdapterOptions adapter;
            adapter.depth_sigma = simulator->config().camera.depth_sigma;
            return adapter;
          }()) {
  controller_.set_keep_all_results(false);
  configured_max_iterations_ =
      controller_.system().config().solver.max_num_iterations;
}

bool DynoJeppRunController::SetSolverIterationLimit(int max_iterations) {
  ceres::Solver::Options options = controller_.system().config().solver;
  options.max_num_iterations =
      max_iterations >= 0 ? max_iterations : configured_max_iterations_;
  controller_.system().set_solver_options(options);
  return true;
}

EgoCommand DynoJeppRunController::Compute(const Frame& frame) {
  const EgoCommand command = controller_.Compute(frame);
  const StepResult& r = controller_.results().back();
  FillEstimationTelemetry(
      controller_.system().estimator(), frame.k, &telemetry_);
  telemetry_.T_world_body = r.ego_pose;
  telemetry_.object_poses.clear();
  for (const ObjectEstimate& o : r.objects) {
    if (o.in_view) telemetry_.object_poses[o.object] = o.L;
  }
  telemetry_.ego_plan = r.plan_poses;
  telemetry_.global_path = controller_.system().global_path();
  telemetry_.local_goal = r.local_goal;
  telemetry_.predictions.clear();
  for (const ObjectPrediction& p : r.predictions) {
    std::vector<Eigen::Vector2d>& points = telemetry_.predictions[p.object];
    for (const SE3d& L : p.poses) points.push_back(L.translation().head<2>());
  }
  telemetry_.solve_seconds = r.solve_seconds;
  telemetry_.iterations = r.iterations;
  telemetry_.status = r.ok ? "ok" : r.reason;
  return command;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (FlowConfig flow : AllFlowConfigs())
    names.push_back(FlowConfigName(flow));
  names.push_back("route");
  return names;
}

namespace {

std::unique_ptr<ReportingController> MakePlainController(
    const std::string& name,
    const Simulator* simulator,
    const Scenario& scenario,
    double cooperation_weight,
    std::string* error) {
  if (name == "route") {
    return std::make_unique<EstimatingRouteController>(
        simulator, ScenarioRoute(scenario), 0.7);
  }
  if (const std::optional<FlowConfig> flow = ParseFlowConfig(name)) {
    try {
      return std::make_unique<DynoJeppRunController>(
          simulator, *flow, cooperation_weight);
    } catch (const std::invalid_argument& e) {
      *error = scenario.path + ": " + e.what();
      return nullptr;
    }
  }
  *error = "unknown controller '" + name + "' (known:";
  for (const std::string& n : ControllerNames()) *error += " " + n;
  *error += ")";
  return nullptr;
}

}  // namespace

std::unique_ptr<ReportingController> MakeController(const std::string& name,
                                                    const Simulator* simulator,
                                                    const Scenario& scenario,
                                                    double cooperation_weight,
                                                    std::string* error) {
  std::unique_ptr<ReportingController> controller =
      MakePlainController(name, simulator, scenario, cooperation_weight, error);
  if (controller == nullptr || scenario.faults.empty()) return controller;
  return std::make_unique<FaultInjectingController>(std::move(controller),
                                                    scenario.faults);
}

}  // namespace sim
}  // namespace dynojepp
