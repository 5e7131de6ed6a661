// Replaying recorded datasets through the estimator, frame by frame.
//
//  * ReplayDataset: a measurement dataset (io/measurement_dataset.h) fed to
//    the Estimator with the same conversion the in-loop users apply
//    (ToFrameInput), so a replay reproduces an in-loop run exactly.
//  * ReplayVdoDataset: a VDO-SLAM layout image sequence (io/vdo_dataset.h)
//    tracked by the RGB-D frontend; the odometry is the frontend's fitted
//    background motion (visual odometry, T_prev_curr = T_{c_k c_{k-1}}^{-1});
//    the body is the camera (T_body_camera = I) and the estimate starts at
//    the first ground-truth camera pose when there is one.
//
// Outputs (WriteReplayOutputs): the camera trajectory in TUM format
// (timestamp tx ty tz qx qy qz qw; T_world_camera = X_k T_body_camera) and
// the ground truth's; DynoSAM-style CSV logs with columns
// frame_id,object_id,tx,ty,tz,qx,qy,qz,qw[,gt_tx,...,gt_qw] for the object
// poses L_k and the frame-to-frame motions ^W_{k-1}H_k (gt: L_k L_{k-1}^{-1}),
// camera_pose_log.csv likewise for the camera; metrics.json (ATE, RPE,
// ME_t, ME_r, frames per second); replay.png (map, trajectories).
//
// With planning (ReplayOptions::plan, the default, when the dataset has a
// map, a goal and the executed velocities): the joint DynoJEPP step
// (pipeline/dynojepp_system.h: estimation, prediction and MPC planning in one
// problem, flow config ReplayOptions::flow) runs open loop on every frame:
// the plans and predictions are computed and written (plans.csv,
// predictions.csv, drawn in replay.png) but not executed, since the recorded
// run is what happened. Without, the Estimator alone.
#ifndef DYNOJEPP_IO_REPLAY_H_
#define DYNOJEPP_IO_REPLAY_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/estimation/status.h"
#include "dynojepp/eval/metrics.h"
#include "dynojepp/frontend/rgbd_frontend.h"
#include "dynojepp/io/measurement_dataset.h"
#include "dynojepp/io/vdo_dataset.h"

namespace dynojepp {

struct ReplayOptions {
  // Called after every frame with (frames done, total, seconds so far).
  std::function<void(int, int, double)> progress;
  int max_frames = -1;  // < 0: all
  // Open-loop DynoJEPP when the dataset allows it (see the file comment).
  bool plan = true;
  int horizon = 0;                // MPC horizon N (0 = MpcConfig default)
  std::string flow = "directed";  // undirected|directed|decoupled|cooperative
};

struct ReplayMetrics {
  double ate = 0.0;  // m
  RelativePoseError rpe;
  MotionErrorSummary me;
};

struct ReplayResult {
  std::string name;
  int frames = 0;
  double seconds = 0.0;  // wall time of the loop (frontend + estimator)
  double dt = 0.1;       // recording period
  SE3d T_body_camera;
  std::map<int64_t, double> times;
  // Final estimates (frames that left the window keep the estimate they had
  // when marginalised).
  std::map<int64_t, SE3d> trajectory;  // X_k = T_world_body
  std::map<int64_t, std::map<int64_t, SE3d>> object_poses;    // j -> k -> L_k
  std::map<int64_t, std::map<int64_t, SE3d>> object_motions;  // ^W_{k-1}H_k
  // Ground truth, when the dataset has it.
  bool has_ground_truth = false;
  std::map<int64_t, SE3d> gt_trajectory;  // T_world_body
  std::map<int64_t, std::map<int64_t, SE3d>> gt_object_poses;
  std::optional<ReplayMetrics> metrics;
  // Counts of observations fed.
  long static_observations = 0;
  long object_observations = 0;
  // Map (resolved path, may be empty) and goal of the dataset.
  std::string map_path;
  std::optional<Eigen::Vector3d> goal;
  // Open-loop planning results (planned = the joint step ran).
  bool planned = false;
  std::string flow;
  int failed_steps = 0;       // steps whose plan failed (braking command)
  std::string first_failure;  // "frame k: reason"
  std::map<int64_t, std::vector<Eigen::Vector3d>> plans;  // k -> x_{k+1..k+N}
  // k -> object -> predicted L_{k+1..k+N}.
  std::map<int64_t, std::map<int64_t, std::vector<SE3d>>> predictions;

  double frames_per_second() const {
    return seconds > 0.0 ? frames / seconds : 0.0;
  }
};

// Estimator options from a "key: value" file (window_size, huber_threshold,
// min_object_points, max_iterations, point_marginalization:
// markov_blanket|marginalize_tracks|drop_observations, stagger_static_tracks:
// true|false, max_motion_init_rotation: rad; EstimatorOptions has their
// meaning); unknown keys and bad values throw ParseError. The joint step
// (plan) takes all but max_iterations and point_marginalization.
void ApplyEstimatorConfig(const std::string& path, EstimatorOptions* options);

// Replays the dataset. options.T_body_camera and initial_pose should come
// from DatasetEstimatorOptions(dataset) (the caller may change the rest).
// dataset_dir resolves the map path ("" = do not resolve).
Result<ReplayResult> ReplayDataset(const MeasurementDataset& dataset,
                                   const EstimatorOptions& estimator_options,
                                   const ReplayOptions& options,
                                   const std::string& dataset_dir = "");

struct VdoReplayOptions {
  RgbdFrontendSettings frontend;
  // Visual-odometry covariance (per axis).
  double vo_sigma_translation = 0.02;  // m
  double vo_sigma_rotation = 0.01;     // rad
  // Point covariance (camera frame), as DatasetNoise.
  double depth_sigma = 0.02;
  double lateral_sigma = 0.01;
};

Result<ReplayResult> ReplayVdoDataset(const VdoDataset& dataset,
                                      const VdoReplayOptions& vdo_options,
                                      const EstimatorOptions& estimator_options,
                                      const ReplayOptions& options);

// Writes camera_trajectory.tum, [groundtruth.tum], camera_pose_log.csv,
// object_pose_log.csv, object_motion_log.csv, [plans.csv (frame_id,step,x,y,
// theta), predictions.csv (frame_id,object_id,step,tx,...,qw)],
// metrics.json, replay.png into
// out_dir (created). Throws std::runtime_error on failure.
void WriteReplayOutputs(const ReplayResult& result, const std::string& out_dir);

// The figure: map (if any), estimated vs ground-truth ego trajectory, object
// trajectories.
cv::Mat DrawReplayFigure(const ReplayResult& result);

// "[#####.....]  12/40 frames  3.1 s  12.9 fps" (no newline).
std::string ProgressBar(int done, int total, double seconds);

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_REPLAY_H_
