// Benchmark of the estimation module: per-frame time (solve + marginalise)
// against the window length and the number of tracked points, on the
// synthetic scene of eval/synthetic_scene.h, with the accuracy reached.
// Not a test: run it on a quiet machine and read the numbers.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ceres/types.h"
#include "dynojepp/estimation/estimator.h"
#include "dynojepp/eval/metrics.h"
#include "dynojepp/eval/synthetic_scene.h"
#include "gflags/gflags.h"

DEFINE_string(windows,
              "5,10,20,40",
              "window lengths (frames), comma separated");
DEFINE_string(static_points, "150,300,600", "static points in the scene");
DEFINE_int32(object_points, 30, "points per object");
DEFINE_int32(frames, 100, "frames per run");
DEFINE_string(policy,
              "tracks",
              "point marginalisation: blanket, tracks (the default), drop or "
              "all_tracks");
DEFINE_int32(anchors,
             -1,
             "tracks policy: dynamic tracks per object kept in the Markov "
             "blanket (-1: all)");
DEFINE_int32(iterations, 10, "max LM iterations per frame");
DEFINE_int32(seed, 1, "scene seed");
DEFINE_bool(head_on,
            false,
            "add a third object driving head-on past the robot "
            "(HeadOnSceneObjects)");
DEFINE_string(linear_solver, "SPARSE_SCHUR", "Ceres linear solver type");
DEFINE_bool(batch,
            true,
            "also run the full batch (no marginalisation) for reference");

namespace {

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1) + 0.5)];
}

void RunOne(const dynojepp::SyntheticScene& scene,
            int window,
            int static_points) {
  dynojepp::EstimatorOptions options;
  options.window_size = window;
  options.solver.max_num_iterations = FLAGS_iterations;
  options.max_anchor_tracks_per_object = FLAGS_anchors;
  ceres::StringToLinearSolverType(FLAGS_linear_solver,
                                  &options.solver.linear_solver_type);
  options.point_marginalization =
      FLAGS_policy == "drop" ? dynojepp::PointMarginalization::kDropObservations
      : FLAGS_policy == "tracks"
          ? dynojepp::PointMarginalization::kMarginalizeTracks
      : FLAGS_policy == "all_tracks"
          ? dynojepp::PointMarginalization::kMarginalizeAllTracks
          : dynojepp::PointMarginalization::kMarkovBlanket;
  dynojepp::Estimator est(options);
  std::vector<double> total_ms, solve_ms, marg_ms, cpu_ms;
  int iterations = 0, residuals = 0;
  double prior_rank = 0;
  for (const dynojepp::FrameInput& in : scene.frames) {
    dynojepp::FrameSummary s;
    const std::clock_t cpu_start = std::clock();
    const dynojepp::Status status = est.AddFrame(in, &s);
    if (!status.ok()) {
      std::fprintf(stderr,
                   "frame %ld: %s\n",
                   static_cast<long>(in.frame),
                   status.message().c_str());
      return;
    }
    // Steady state: the window is full (batch: its last 10 frames).
    if (in.frame >= std::min(window, FLAGS_frames - 10)) {
      cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - cpu_start) /
                       CLOCKS_PER_SEC);
      solve_ms.push_back(1e3 * s.solve_seconds);
      marg_ms.push_back(1e3 * s.marginalize_seconds);
      total_ms.push_back(1e3 * (s.solve_seconds + s.marginalize_seconds));
      iterations += s.iterations;
      prior_rank += s.prior_rank;
      residuals = std::max(residuals, s.num_residual_blocks);
    }
  }
  std::map<int64_t, std::map<int64_t, dynojepp::SE3d>> motions;
  for (int64_t o : est.Objects()) motions[o] = est.FrameToFrameMotions(o);
  const auto me = dynojepp::MeanMotionError(motions, scene.gt_object_poses);
  const double ate =
      dynojepp::AbsoluteTrajectoryError(est.Trajectory(), scene.gt_poses);
  const auto rpe =
      dynojepp::OneFrameRelativePoseError(est.Trajectory(), scene.gt_poses);
  const double n = std::max<size_t>(1, total_ms.size());
  std::printf(
      "%7s %6d %7d | %8.2f %8.2f %8.2f %8.2f | %8.2f %8.2f | %5.1f %7d %6.0f | "
      "%7.4f "
      "%7.4f %6.3f | %7.4f %6.3f\n",
      window > FLAGS_frames ? "batch" : std::to_string(window).c_str(),
      static_points,
      FLAGS_object_points,
      Percentile(total_ms, 0.5),
      Percentile(cpu_ms, 0.5),
      Percentile(total_ms, 0.95),
      total_ms.empty() ? 0.0
                       : *std::max_element(total_ms.begin(), total_ms.end()),
      Percentile(solve_ms, 0.5),
      Percentile(marg_ms, 0.5),
      iterations / n,
      residuals,
      prior_rank / n,
      ate,
      me.me_t,
      me.me_r_deg,
      rpe.rmse_t,
      rpe.rmse_r_deg);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  std::printf("policy %s, %s, %d frames, %d LM iterations max, one thread\n",
              FLAGS_policy.c_str(),
              FLAGS_linear_solver.c_str(),
              FLAGS_frames,
              FLAGS_iterations);
  std::printf(
      "%7s %6s %7s | %8s %8s %8s %8s | %8s %8s | %5s %7s %6s | %7s %7s %6s | "
      "%7s "
      "%6s\n",
      "window",
      "static",
      "obj_pts",
      "med_ms",
      "cpu_med",
      "p95_ms",
      "max_ms",
      "solve",
      "marg",
      "iters",
      "resid",
      "prior",
      "ATE_m",
      "ME_t_m",
      "ME_r",
      "RPE_t",
      "RPE_r");
  for (int sp : ParseList(FLAGS_static_points)) {
    dynojepp::SyntheticSceneOptions so;
    so.frames = FLAGS_frames;
    so.static_points = sp;
    so.points_per_object = FLAGS_object_points;
    so.seed = FLAGS_seed;
    if (FLAGS_head_on) so.objects = dynojepp::HeadOnSceneObjects();
    const dynojepp::SyntheticScene scene = dynojepp::MakeSyntheticScene(so);
    for (int w : ParseList(FLAGS_windows)) RunOne(scene, w, sp);
    if (FLAGS_batch) RunOne(scene, FLAGS_frames + 1, sp);
  }
  return 0;
}
