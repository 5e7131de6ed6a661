#include "dynojepp/eval/run_record.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace dynojepp {

std::optional<MotionErrorSummary> MotionErrorAverager::AddStep(
    const std::map<int64_t, std::map<int64_t, SE3d>>& estimated_motions,
    const std::map<int64_t, std::map<int64_t, SE3d>>& gt_poses) {
  MotionErrorSummary s = MeanMotionError(estimated_motions, gt_poses);
  if (s.per_object.empty()) return std::nullopt;
  ++steps_;
  sum_t_ += s.me_t;
  sum_r_ += s.me_r_deg;
  return s;
}

std::map<int64_t, std::map<int64_t, SE3d>> GroundTruthObjectPoses(
    const std::vector<sim::GroundTruthFrame>& ground_truth) {
  std::map<int64_t, std::map<int64_t, SE3d>> poses;
  for (const sim::GroundTruthFrame& f : ground_truth) {
    for (const sim::ObjectGroundTruth& o : f.objects) {
      poses[o.object_id][f.k] = o.T_world_object;
    }
  }
  return poses;
}

std::map<int64_t, SE3d> GroundTruthEgoTrajectory(
    const std::vector<sim::GroundTruthFrame>& ground_truth) {
  std::map<int64_t, SE3d> poses;
  for (const sim::GroundTruthFrame& f : ground_truth)
    poses[f.k] = f.T_world_body;
  return poses;
}

namespace {

double NearestObjectGap(const sim::GroundTruthFrame& f,
                        const std::map<int, double>& radii,
                        double ego_radius) {
  double gap = std::numeric_limits<double>::infinity();
  for (const sim::ObjectGroundTruth& o : f.objects) {
    auto r = radii.find(o.object_id);
    const double radius = r == radii.end() ? 0.0 : r->second;
    const double d =
        std::hypot(o.pose.x - f.ego_pose.x, o.pose.y - f.ego_pose.y);
    gap = std::min(gap, d - radius - ego_radius);
  }
  return gap;
}

}  // namespace

RunRecord RecordEpisode(sim::Simulator* simulator,
                        sim::ReportingController* controller,
                        const RecordOptions& options) {
  RunRecord record;
  record.dt = simulator->config().dt;
  record.ego_radius = simulator->config().ego.radius;
  for (const sim::ObjectSpec& o : simulator->config().objects) {
    record.object_radii[o.id] = o.radius;
  }
  std::map<int64_t, std::map<int64_t, SE3d>> gt_poses;
  while (simulator->status() == sim::EpisodeStatus::kRunning) {
    const sim::Frame& frame = simulator->frame();
    const sim::GroundTruthFrame& gt = simulator->ground_truth().back();
    for (const sim::ObjectGroundTruth& o : gt.objects) {
      gt_poses[o.object_id][gt.k] = o.T_world_object;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const sim::EgoCommand command = controller->Compute(frame);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    const sim::StepTelemetry& t = controller->telemetry();

    StepRecord step;
    step.k = frame.k;
    step.time = frame.time;
    step.gt_ego = gt.ego_pose;
    step.T_world_body_est = t.T_world_body;
    step.object_poses_est = t.object_poses;
    step.command = command;
    step.step_seconds = seconds;
    step.solve_seconds = t.solve_seconds;
    step.iterations = t.iterations;
    step.status = t.status;
    step.nearest_object_gap =
        NearestObjectGap(gt, record.object_radii, record.ego_radius);
    if (auto me = record.motion_error.AddStep(t.object_motions, gt_poses)) {
      step.me_t = me->me_t;
      step.me_r_deg = me->me_r_deg;
    }
    record.steps.push_back(std::move(step));
    if (options.on_step) {
      record.ground_truth = simulator->ground_truth();
      options.on_step(record, t);
    }
    simulator->Step(command);
  }
  record.ground_truth = simulator->ground_truth();
  record.episode = simulator->summary();
  record.last = controller->telemetry();
  return record;
}

}  // namespace dynojepp
