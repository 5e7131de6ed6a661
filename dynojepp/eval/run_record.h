// Closed-loop runs with evaluation: RecordEpisode drives a Simulator with a
// ReportingController (sim/run_telemetry.h) and keeps, per step, the ground
// truth, the controller's estimates and command, the wall time of its step
// and the paper's per-step motion error (DESIGN §7: at step k, the ME of the
// object trajectory estimated so far, i.e. of the motions ^W_{j-1}H_j, j <= k,
// as the controller reports them at k, against the ground truth up to k).
#ifndef DYNOJEPP_EVAL_RUN_RECORD_H_
#define DYNOJEPP_EVAL_RUN_RECORD_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dynojepp/eval/metrics.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/sim/ego_command.h"
#include "dynojepp/sim/run_telemetry.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

// Averages a per-step quantity over the steps at which it is defined: the
// paper's "ME averaged over the run" (steps before any object has a motion
// estimate have no ME and do not count).
class MotionErrorAverager {
 public:
  // Adds the ME of one step; returns it (nullopt if no object had a usable
  // frame, which leaves the averages unchanged).
  std::optional<MotionErrorSummary> AddStep(
      const std::map<int64_t, std::map<int64_t, SE3d>>& estimated_motions,
      const std::map<int64_t, std::map<int64_t, SE3d>>& gt_poses);
  int steps() const { return steps_; }
  double mean_me_t() const { return steps_ > 0 ? sum_t_ / steps_ : 0.0; }
  double mean_me_r_deg() const { return steps_ > 0 ? sum_r_ / steps_ : 0.0; }

 private:
  int steps_ = 0;
  double sum_t_ = 0.0;
  double sum_r_ = 0.0;
};

struct StepRecord {
  int k = 0;
  double time = 0.0;
  sim::PlanarPose gt_ego;
  std::optional<SE3d> T_world_body_est;
  std::map<int64_t, SE3d> object_poses_est;
  sim::EgoCommand command;
  double step_seconds = 0.0;   // wall time of Controller::Compute
  double solve_seconds = 0.0;  // as the controller reported it
  int iterations = 0;
  std::string status;
  // Motion error of the trajectory estimated so far (absent: no estimate).
  std::optional<double> me_t;
  std::optional<double> me_r_deg;
  // Ground-truth footprint gap to the nearest object at frame k (+inf: no
  // objects).
  double nearest_object_gap = 0.0;
};

struct RunRecord {
  std::vector<StepRecord> steps;  // one per Compute call, k = 0, 1, ...
  std::vector<sim::GroundTruthFrame> ground_truth;  // frames 0..steps
  sim::EpisodeSummary episode;
  std::map<int, double> object_radii;  // object id -> radius
  double ego_radius = 0.0;
  double dt = 0.1;
  MotionErrorAverager motion_error;
  // The telemetry of the last step: final trajectories, the last plan.
  sim::StepTelemetry last;
};

struct RecordOptions {
  // Called after every Compute with the record so far (its last step is k)
  // and the step's telemetry, before the simulator steps (for frames).
  std::function<void(const RunRecord&, const sim::StepTelemetry&)> on_step;
};

RunRecord RecordEpisode(sim::Simulator* simulator,
                        sim::ReportingController* controller,
                        const RecordOptions& options = {});

// Ground-truth object poses by object and frame (T_world_object).
std::map<int64_t, std::map<int64_t, SE3d>> GroundTruthObjectPoses(
    const std::vector<sim::GroundTruthFrame>& ground_truth);
std::map<int64_t, SE3d> GroundTruthEgoTrajectory(
    const std::vector<sim::GroundTruthFrame>& ground_truth);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_RUN_RECORD_H_
