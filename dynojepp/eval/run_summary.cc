#include "dynojepp/eval/run_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Fmt(const char* format, double x) {
  if (std::isnan(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, x);
  return buf;
}

}  // namespace

SampleStats ComputeSampleStats(std::vector<double> values) {
  SampleStats s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  s.median =
      n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  // Nearest rank: the smallest value with at least 95 % of the samples <= it.
  const size_t rank = static_cast<size_t>(std::ceil(0.95 * n));
  s.p95 = values[std::max<size_t>(rank, 1) - 1];
  s.max = values.back();
  return s;
}

RunSummary SummarizeRun(const RunRecord& record,
                        const std::string& scenario,
                        const std::string& config,
                        double cooperation_weight,
                        unsigned seed) {
  RunSummary s;
  s.scenario = scenario;
  s.config = config;
  s.cooperation_weight = cooperation_weight;
  s.seed = seed;
  s.status = sim::ToString(record.episode.status);
  s.success = record.episode.status == sim::EpisodeStatus::kReachedGoal;
  s.steps = record.episode.steps;
  s.me_steps = record.motion_error.steps();
  s.me_t = s.me_steps > 0 ? record.motion_error.mean_me_t() : kNaN;
  s.me_r_deg = s.me_steps > 0 ? record.motion_error.mean_me_r_deg() : kNaN;
  const std::map<int64_t, SE3d> gt =
      GroundTruthEgoTrajectory(record.ground_truth);
  s.ate = record.last.ego_trajectory.empty()
              ? kNaN
              : AbsoluteTrajectoryError(record.last.ego_trajectory, gt);
  std::map<int64_t, SE3d> online;
  for (const StepRecord& step : record.steps) {
    if (step.T_world_body_est) online[step.k] = *step.T_world_body_est;
  }
  s.ate_online = online.empty() ? kNaN : AbsoluteTrajectoryError(online, gt);
  s.min_object_clearance = record.episode.min_object_clearance;
  s.min_static_clearance = record.episode.min_static_clearance;
  s.path_length = record.episode.path_length;
  s.colliding_object_id = record.episode.colliding_object_id;
  std::vector<double> ms;
  double iterations = 0.0;
  for (const StepRecord& step : record.steps) {
    ms.push_back(1e3 * step.step_seconds);
    iterations += step.iterations;
  }
  s.step_ms = ComputeSampleStats(ms);
  s.mean_iterations =
      record.steps.empty() ? 0.0 : iterations / record.steps.size();
  return s;
}

JsonValue RunSummaryToJson(const RunSummary& s) {
  JsonValue j = JsonValue::Object();
  j.Set("scenario", s.scenario);
  j.Set("config", s.config);
  j.Set("cooperation_weight", s.cooperation_weight);
  j.Set("seed", static_cast<double>(s.seed));
  j.Set("status", s.status);
  j.Set("success", s.success);
  j.Set("steps", s.steps);
  j.Set("me_r_deg", s.me_r_deg);
  j.Set("me_t_m", s.me_t);
  j.Set("me_steps", s.me_steps);
  j.Set("ate_m", s.ate);
  j.Set("ate_online_m", s.ate_online);
  j.Set("min_object_clearance_m", s.min_object_clearance);
  j.Set("min_static_clearance_m", s.min_static_clearance);
  j.Set("path_length_m", s.path_length);
  JsonValue t = JsonValue::Object();
  t.Set("median", s.step_ms.median);
  t.Set("p95", s.step_ms.p95);
  t.Set("max", s.step_ms.max);
  t.Set("count", s.step_ms.count);
  j.Set("step_time_ms", t);
  j.Set("mean_iterations", s.mean_iterations);
  j.Set("colliding_object_id", s.colliding_object_id);
  return j;
}

std::string FormatRunSummary(const RunSummary& s) {
  std::ostringstream out;
  out << s.scenario << " [" << s.config;
  if (s.config == "cooperative") out << " w=" << s.cooperation_weight;
  out << ", seed " << s.seed << "]: " << s.status
      << (s.success ? " (success)" : " (failure)") << " after " << s.steps
      << " steps";
  if (s.colliding_object_id >= 0)
    out << ", hit object " << s.colliding_object_id;
  out << "\n";
  out << "  ME_r " << Fmt("%.3f", s.me_r_deg) << " deg, ME_t "
      << Fmt("%.4f", s.me_t) << " m (over " << s.me_steps << " steps), ATE "
      << Fmt("%.4f", s.ate) << " m (online " << Fmt("%.4f", s.ate_online)
      << " m)\n";
  out << "  min object gap " << Fmt("%.3f", s.min_object_clearance)
      << " m, min static clearance " << Fmt("%.3f", s.min_static_clearance)
      << " m, path " << Fmt("%.2f", s.path_length) << " m\n";
  out << "  controller step time median " << Fmt("%.2f", s.step_ms.median)
      << " ms, p95 " << Fmt("%.2f", s.step_ms.p95) << " ms, max "
      << Fmt("%.2f", s.step_ms.max) << " ms; " << Fmt("%.1f", s.mean_iterations)
      << " iterations per step\n";
  return out.str();
}

std::string StepLogCsv(const RunRecord& record) {
  std::ostringstream out;
  out << "k,time,gt_x,gt_y,gt_theta,est_x,est_y,est_theta,est_position_error,"
         "command_kind,command_linear,command_angular,step_ms,solve_ms,"
         "iterations,me_t_so_far,me_r_deg_so_far,nearest_object_gap,"
         "objects_estimated,status\n";
  char buf[512];
  for (const StepRecord& s : record.steps) {
    double ex = kNaN, ey = kNaN, eth = kNaN, err = kNaN;
    if (s.T_world_body_est) {
      const Eigen::Vector3d p = ToPlanar(*s.T_world_body_est);
      ex = p.x();
      ey = p.y();
      eth = p.z();
      err = std::hypot(ex - s.gt_ego.x, ey - s.gt_ego.y);
    }
    std::string status = s.status;
    std::replace(status.begin(), status.end(), ',', ';');
    std::replace(status.begin(), status.end(), '\n', ' ');
    std::snprintf(buf,
                  sizeof(buf),
                  "%d,%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%s,%.6f,%.6f,"
                  "%.4f,%.4f,%d,%.6f,%.6f,%.6f,%zu,",
                  s.k,
                  s.time,
                  s.gt_ego.x,
                  s.gt_ego.y,
                  s.gt_ego.theta,
                  ex,
                  ey,
                  eth,
                  err,
                  s.command.kind == sim::EgoCommand::Kind::kVelocity
                      ? "velocity"
                      : "acceleration",
                  s.command.linear,
                  s.command.angular,
                  1e3 * s.step_seconds,
                  1e3 * s.solve_seconds,
                  s.iterations,
                  s.me_t.value_or(kNaN),
                  s.me_r_deg.value_or(kNaN),
                  s.nearest_object_gap,
                  s.object_poses_est.size());
    out << buf << status << "\n";
  }
  return out.str();
}

bool WriteStepLogCsv(const std::string& path,
                     const RunRecord& record,
                     std::string* error) {
  std::ofstream file(path);
  if (!file) {
    *error = path + ": cannot open for writing";
    return false;
  }
  file << StepLogCsv(record);
  if (!file) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace dynojepp
