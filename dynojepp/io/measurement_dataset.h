// A recorded measurement dataset: what the estimator consumes frame by frame
// (odometry, 3D point observations with track and object ids, optional
// global pose), its calibration and noise, optional ground truth, and
// optionally the map and goal of the run. Text, diffable, full precision
// (every double is written with %.17g, so a write -> read round trip is
// exact).
//
// A dataset is a directory:
//   dataset.yaml     header, "key: value" (io/key_value_file.h):
//                      format: dynojepp_measurements   version: 1
//                      name, dt (s), T_body_camera (tx ty tz qx qy qz qw),
//                      initial_pose (7 numbers; the estimator's X_0 prior
//                      when frame 0 has no global pose), depth_sigma,
//                      lateral_sigma (m; point covariance in the camera
//                      frame: depth_sigma^2 u u' + lateral_sigma^2 I,
//                      u = p / p_z), odometry_sigma_translation,
//                      odometry_sigma_rotation (per step, per axis),
//                      gps_sigma_position (m), gps_sigma_yaw (rad, 0 = no
//                      yaw), objects (ids, "none" if there are none),
//                      ground_truth (true/false), optional map (map_server
//                      YAML, relative to the dataset directory), start and
//                      goal (x y theta); optional ego_radius,
//                      ego_max_speed, ego_max_yaw_rate (m, m/s, rad/s) and
//                      object_radii (one per object, in the order of
//                      objects) for planning.
//   frames.txt       frame time                    (one line per frame;
//                                                   consecutive ids)
//   odometry.txt     frame tx ty tz qx qy qz qw    (T_prev_curr, every frame
//                                                   but the first)
//   points.txt       frame track object x y z      (object -1 = static;
//                                                   p in the camera frame)
//   gps.txt          frame x y z yaw               (optional fixes)
//   velocity.txt     frame v omega                 (optional: the ego's
//                                                   executed velocity over
//                                                   the last step, every
//                                                   frame; for planning)
//   groundtruth.txt  frame tx ty tz qx qy qz qw    (T_world_body, every
//                                                   frame, if ground_truth)
//   objects_gt.txt   frame object tx ty tz qx qy qz qw  (T_world_object)
// Every value but the times (which only must increase) and the ids must be
// at most kMaxDatasetValue (1e6) in magnitude: coordinates in m, sigmas,
// radii, speeds, dt; a finite 1e300 would overflow to inf in the
// covariances and residuals downstream, so it is a ParseError naming the
// file, line and column like any other bad value.
// '#' starts a comment line; columns are separated by spaces. Lines of a
// file are in frame order. Every error found by the reader names the file,
// the line and the column: "points.txt:12: column 3 (object): unknown object
// id 7 (dataset.yaml declares objects 0 1)".
#ifndef DYNOJEPP_IO_MEASUREMENT_DATASET_H_
#define DYNOJEPP_IO_MEASUREMENT_DATASET_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/estimation/estimator.h"
#include "dynojepp/estimation/status.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/io/key_value_file.h"

namespace dynojepp {

// The largest magnitude of a dataset value (see the file comment).
constexpr double kMaxDatasetValue = 1e6;

struct DatasetPoint {
  int64_t track_id = 0;
  int64_t object_id = kStaticObject;  // -1 static, else a declared object
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();
};

struct DatasetGlobalPose {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double yaw = 0.0;  // used when gps_sigma_yaw > 0
};

struct DatasetObjectPose {
  int64_t object_id = 0;
  SE3d T_world_object;
};

struct DatasetFrame {
  int64_t frame = 0;
  double time = 0.0;
  std::optional<SE3d> odometry;  // T_prev_curr; absent on the first frame
  std::vector<DatasetPoint> points;
  std::optional<DatasetGlobalPose> global_pose;
  // Executed (v, omega) over the step k-1 -> k (zero at the first frame).
  std::optional<Eigen::Vector2d> velocity;
  // Ground truth (when the dataset has it).
  std::optional<SE3d> T_world_body;
  std::vector<DatasetObjectPose> objects;
};

struct DatasetNoise {
  double depth_sigma = 0.1;     // m, along the ray
  double lateral_sigma = 0.01;  // m, isotropic floor
  double odometry_sigma_translation = 0.01;
  double odometry_sigma_rotation = 0.005;
  double gps_sigma_position = 0.1;
  double gps_sigma_yaw = 0.02;  // 0 = fixes carry no yaw
};

struct MeasurementDataset {
  std::string name;
  double dt = 0.1;
  SE3d T_body_camera;
  SE3d initial_pose;
  DatasetNoise noise;
  std::vector<int64_t> object_ids;  // sorted, unique
  bool has_ground_truth = false;
  // Map (as written in dataset.yaml: relative to the dataset directory, or
  // absolute) and the run's start and goal [x, y, theta].
  std::string map;
  std::optional<Eigen::Vector3d> start;
  std::optional<Eigen::Vector3d> goal;
  // Ego footprint and limits (0 = not given) and object radii (by id; empty
  // or one per object).
  double ego_radius = 0.0;
  double ego_max_speed = 0.0;
  double ego_max_yaw_rate = 0.0;
  std::map<int64_t, double> object_radii;
  std::vector<DatasetFrame> frames;
};

// Writes dir/dataset.yaml and the line files (creates dir). Throws
// std::runtime_error if a file cannot be written, std::invalid_argument if
// the dataset is not valid (same rules as the reader).
void WriteMeasurementDataset(const MeasurementDataset& dataset,
                             const std::string& dir);

// Reads and validates; throws ParseError naming file, line and column at the
// first problem (files are checked in the order dataset.yaml, frames.txt,
// odometry.txt, points.txt, gps.txt, groundtruth.txt, objects_gt.txt).
MeasurementDataset ReadMeasurementDataset(const std::string& dir);

// ReadMeasurementDataset as a Status (the message of the first error).
Status ValidateMeasurementDataset(const std::string& dir);

// The map path resolved against the dataset directory ("" if none).
std::string ResolveDatasetMap(const MeasurementDataset& dataset,
                              const std::string& dir);

// The estimator's options and per-frame input for a dataset (the covariances
// from the header's noise). Used both by the recorder's in-loop users and by
// replay, so both feed the estimator the same numbers.
EstimatorOptions DatasetEstimatorOptions(const MeasurementDataset& dataset);
Eigen::Matrix3d DatasetPointCovariance(const DatasetNoise& noise,
                                       const Eigen::Vector3d& p_camera);
FrameInput ToFrameInput(const DatasetNoise& noise, const DatasetFrame& frame);

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_MEASUREMENT_DATASET_H_
