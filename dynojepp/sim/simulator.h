// The deterministic 2D simulator of the paper's experiments (DESIGN §6): a
// map, a differential-drive ego robot with an RGB-D camera, odometry and
// GPS, and dynamic objects. Each step the controller reads the frame's
// measurements (frame()) and answers with a command (Step()).
//
// Step k -> k+1: the objects choose their commands from the state at k (the
// reactive ones see the ego at k), the ego executes its command, both are
// integrated exactly over dt; collisions are checked at `substeps` evenly
// spaced instants of the step (exact disc tests, collision.h) and the
// episode ends at the first instant in contact, the poses recorded there.
// Then the goal is checked, the ground truth of k+1 recorded and frame k+1
// measured. Every noise source has its own RNG stream derived from the seed,
// so a run is reproducible bit for bit.
#ifndef DYNOJEPP_SIM_SIMULATOR_H_
#define DYNOJEPP_SIM_SIMULATOR_H_

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/camera.h"
#include "dynojepp/sim/ego_command.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/object_agent.h"
#include "dynojepp/sim/pose_sensors.h"
#include "dynojepp/sim/reactive_avoidance.h"
#include "dynojepp/sim/rgbd_sensor.h"
#include "dynojepp/sim/static_landmarks.h"

namespace dynojepp {
namespace sim {

struct EgoParams {
  double radius = 0.3;        // m, circular footprint
  double max_speed = 1.0;     // m/s, |v| limit
  double max_yaw_rate = 1.5;  // rad/s, |omega| limit
};

struct SimulatorConfig {
  double dt = 0.1;  // s
  int max_steps = 500;
  int substeps = 10;            // collision checks per step
  double goal_tolerance = 0.3;  // m, ego centre to goal position
  std::uint32_t seed = 0;
  PlanarPose ego_start;
  PlanarPose ego_goal;  // the heading is informative only
  EgoParams ego;
  CameraModel camera;
  StaticLandmarkOptions landmarks;
  PoseSensorParams pose_sensors;
  ReactiveAvoidanceParams avoidance;
  std::vector<ObjectSpec> objects;
};

enum class EpisodeStatus {
  kRunning,
  kReachedGoal,
  kStaticCollision,
  kObjectCollision,
  kTimeout,
};

std::string ToString(EpisodeStatus status);

struct EpisodeSummary {
  EpisodeStatus status = EpisodeStatus::kRunning;
  int steps = 0;
  double path_length = 0.0;  // m, ego
  // Smallest ego-footprint-to-object-footprint gap over the run (m).
  double min_object_clearance = std::numeric_limits<double>::infinity();
  // Smallest ego-footprint-to-occupied-cell gap, looked for within 2 m.
  double min_static_clearance = std::numeric_limits<double>::infinity();
  int colliding_object_id = -1;
  int invalid_commands = 0;
};

class Simulator {
 public:
  // The map is copied. Object track ids follow the static landmarks': object
  // j's points get consecutive ids after those of object j-1.
  Simulator(const SimulatorConfig& config, const OccupancyGrid& map);

  // The measurements of the current frame k.
  const Frame& frame() const { return frame_; }
  // Advances one step with the command; returns the status afterwards. Does
  // nothing once the episode has ended.
  EpisodeStatus Step(const EgoCommand& command);

  EpisodeStatus status() const { return summary_.status; }
  const EpisodeSummary& summary() const { return summary_; }
  int k() const { return k_; }
  const std::vector<GroundTruthFrame>& ground_truth() const {
    return ground_truth_;
  }
  const SimulatorConfig& config() const { return config_; }
  const OccupancyGrid& map() const { return map_; }
  const RgbdSensor& sensor() const { return sensor_; }
  const std::vector<ObjectAgent>& objects() const { return agents_; }
  const PlanarPose& ego_pose() const { return ego_pose_; }
  const Twist2& ego_twist() const { return ego_twist_; }

 private:
  Twist2 ExecutedVelocity(const EgoCommand& command);
  void RecordGroundTruth();
  void MeasureFrame(const SE3d& T_world_body_prev, bool has_prev);
  void UpdateClearances();
  std::vector<SensedObject> SensedObjects() const;

  SimulatorConfig config_;
  OccupancyGrid map_;
  RgbdSensor sensor_;
  std::vector<ObjectAgent> agents_;
  std::vector<std::vector<Eigen::Vector3d>> object_points_;
  std::vector<int> object_first_track_id_;
  std::mt19937 depth_rng_;
  std::mt19937 odometry_rng_;
  std::mt19937 gps_rng_;
  int k_ = 0;
  PlanarPose ego_pose_;
  Twist2 ego_twist_;
  Frame frame_;
  std::vector<GroundTruthFrame> ground_truth_;
  EpisodeSummary summary_;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_SIMULATOR_H_
