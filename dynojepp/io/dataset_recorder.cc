#include "dynojepp/io/dataset_recorder.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {

RecorderOptions RecorderOptionsFor(const sim::Scenario& scenario) {
  RecorderOptions o;
  o.name = scenario.name;
  o.map_path = scenario.map_path;
  const sim::SimulatorConfig& c = scenario.config;
  o.start = Eigen::Vector3d(c.ego_start.x, c.ego_start.y, c.ego_start.theta);
  o.goal = Eigen::Vector3d(c.ego_goal.x, c.ego_goal.y, c.ego_goal.theta);
  return o;
}

MeasurementDataset DatasetHeaderFor(const sim::SimulatorConfig& config,
                                    const RecorderOptions& options) {
  MeasurementDataset d;
  d.name = options.name;
  d.dt = config.dt;
  d.T_body_camera = config.camera.T_body_camera;
  const Eigen::Vector3d start =
      options.start
          ? *options.start
          : Eigen::Vector3d(
                config.ego_start.x, config.ego_start.y, config.ego_start.theta);
  d.initial_pose = FromPlanar(start.x(), start.y(), start.z());
  d.noise.depth_sigma = config.camera.depth_sigma;
  d.noise.lateral_sigma = options.lateral_sigma;
  const sim::PoseSensorParams& p = config.pose_sensors;
  d.noise.odometry_sigma_translation = p.odometry_sigma_translation;
  d.noise.odometry_sigma_rotation = p.odometry_sigma_rotation;
  d.noise.gps_sigma_position = p.gps_sigma_position;
  d.noise.gps_sigma_yaw = p.gps_sigma_yaw;
  for (const sim::ObjectSpec& o : config.objects) d.object_ids.push_back(o.id);
  std::sort(d.object_ids.begin(), d.object_ids.end());
  d.has_ground_truth = true;
  d.map = options.map_path;
  d.start = options.start;
  d.goal = options.goal;
  d.ego_radius = config.ego.radius;
  d.ego_max_speed = config.ego.max_speed;
  d.ego_max_yaw_rate = config.ego.max_yaw_rate;
  for (const sim::ObjectSpec& o : config.objects)
    d.object_radii[o.id] = o.radius;
  return d;
}

DatasetFrame ToDatasetFrame(const sim::Frame& frame) {
  DatasetFrame f;
  f.frame = frame.k;
  f.time = frame.time;
  if (frame.odometry) f.odometry = frame.odometry->T_prev_curr;
  f.points.reserve(frame.static_points.size() + frame.object_points.size());
  for (const sim::StaticPointMeasurement& m : frame.static_points) {
    f.points.push_back({m.track_id, kStaticObject, m.p_camera});
  }
  for (const sim::ObjectPointMeasurement& m : frame.object_points) {
    f.points.push_back({m.track_id, m.object_id, m.p_camera});
  }
  f.velocity =
      Eigen::Vector2d(frame.executed_velocity.v, frame.executed_velocity.omega);
  if (frame.global_pose) {
    f.global_pose =
        DatasetGlobalPose{frame.global_pose->p_world, frame.global_pose->yaw};
  }
  return f;
}

void AddGroundTruth(const sim::GroundTruthFrame& gt, DatasetFrame* frame) {
  frame->T_world_body = gt.T_world_body;
  frame->objects.clear();
  for (const sim::ObjectGroundTruth& o : gt.objects) {
    frame->objects.push_back({o.object_id, o.T_world_object});
  }
}

DatasetRecorder::DatasetRecorder(const sim::Simulator* simulator,
                                 sim::Controller* inner,
                                 const RecorderOptions& options)
    : simulator_(simulator), inner_(inner), options_(options) {}

void DatasetRecorder::Record(const sim::Frame& frame) {
  frames_.push_back(ToDatasetFrame(frame));
}

sim::EgoCommand DatasetRecorder::Compute(const sim::Frame& frame) {
  Record(frame);
  if (inner_ == nullptr) return sim::EgoCommand::Velocity(0.0, 0.0);
  return inner_->Compute(frame);
}

MeasurementDataset DatasetRecorder::dataset() const {
  MeasurementDataset d = DatasetHeaderFor(simulator_->config(), options_);
  d.frames = frames_;
  const std::vector<sim::GroundTruthFrame>& gt = simulator_->ground_truth();
  for (DatasetFrame& f : d.frames) {
    const auto it = std::find_if(
        gt.begin(), gt.end(), [&](const auto& g) { return g.k == f.frame; });
    if (it == gt.end()) {
      throw std::runtime_error("DatasetRecorder: no ground truth of frame " +
                               std::to_string(f.frame));
    }
    AddGroundTruth(*it, &f);
  }
  return d;
}

void DatasetRecorder::Save(const std::string& dir) const {
  MeasurementDataset d = dataset();
  if (!d.map.empty()) {
    // Relative to the dataset directory, so that the dataset can move with
    // the map.
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    const fs::path map = fs::absolute(d.map, ec);
    const fs::path rel = fs::relative(map, fs::absolute(dir, ec), ec);
    // Relative when the two are close (at most two levels up), else absolute.
    int up = 0;
    for (const fs::path& part : rel) up += part == "..";
    d.map = (!ec && !rel.empty() && up <= 2) ? rel.string() : map.string();
  }
  WriteMeasurementDataset(d, dir);
}

ScopedRecording::ScopedRecording(const std::string& dir,
                                 const sim::Scenario& scenario,
                                 const sim::Simulator* simulator,
                                 sim::Controller** controller)
    : dir_(dir) {
  if (dir.empty()) return;
  recorder_ = std::make_unique<DatasetRecorder>(
      simulator, *controller, RecorderOptionsFor(scenario));
  *controller = recorder_.get();
}

ScopedRecording::~ScopedRecording() {
  if (!recorder_) return;
  try {
    recorder_->Save(dir_);
    std::fprintf(stderr,
                 "recorded %d frames into %s\n",
                 recorder_->frames(),
                 dir_.c_str());
  } catch (const std::exception& e) {
    std::fprintf(
        stderr, "recording into %s failed: %s\n", dir_.c_str(), e.what());
  }
}

}  // namespace dynojepp
