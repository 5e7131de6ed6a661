// The step benchmark (issue #8): time of the whole joint DynoJEPP step
// (pipeline/dynojepp_system.h: estimation, prediction and planning in one
// solve) on a reproducible simulated scene, per flow config, and its growth
// with the MPC horizon N, the number of objects, the window length and the
// number of tracked points.
//
// The scene (MakeBenchScene): a straight corridor (two walls at y = +-3 m in
// an otherwise empty map), the ego driven blind along its centre line by the
// simulator's RouteController (sim/route_controller.h), and `num_objects`
// objects walking ahead of it in the same direction at the same speed,
// started on distinct bearings (+-14, +-30, +-5, +-42 deg at 3.3-7 m), so
// all of them stay in view, unoccluded, for the whole run. The camera sees the
// static landmarks the simulator puts on the walls
// (StaticLandmarkOptions::spacing sets their density) and the objects' surface
// points (sim/dynamic_object.h).
//
// The frames are recorded once and fed open loop, identically, to every
// config (the plans are computed but not executed): the configs differ only
// in how they solve the same inputs. Times are wall clock of
// DynoJeppSystem::Step (StepResult::step_seconds), over the frames from
// `warmup` on (the window full).
#ifndef DYNOJEPP_EVAL_STEP_BENCHMARK_H_
#define DYNOJEPP_EVAL_STEP_BENCHMARK_H_

#include <functional>
#include <string>
#include <vector>

#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "dynojepp/sim/measurements.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

struct BenchSceneOptions {
  int frames = 60;
  int num_objects = 3;
  // Static landmark spacing along the walls (m); 4 heights. 0.16 m gives
  // ~270 static points in view per frame (and ~12 points per object).
  double landmark_spacing = 0.16;
  double ego_speed = 0.8;  // m/s, also the objects' speed
  uint32_t seed = 1;
};

struct BenchScene {
  sim::SimulatorConfig sim_config;
  OccupancyGrid map;
  std::vector<sim::Frame> frames;
  // Mean observations per frame.
  double mean_static_points = 0.0;
  double mean_object_points = 0.0;
  double mean_objects_in_view = 0.0;
  std::string end_status;  // the simulator's status after the last frame
};

// Throws std::invalid_argument for frames < 1, num_objects outside [0, 8] or
// a non-positive spacing or speed.
BenchScene MakeBenchScene(const BenchSceneOptions& options);

struct BenchRunOptions {
  FlowConfig flow = FlowConfig::kDirected;
  int window = 20;
  int horizon = 30;
  // Steps before this index are not timed (0: the window length).
  int warmup = 0;
  // Applied to the DynoJeppConfig after the defaults (for the optimisation
  // ablations); may be empty.
  std::function<void(DynoJeppConfig*)> tweak;
};

// Where one step's time went (wall clock, ms; from the StepResult's stage
// reports and Ceres' Solver::Summary timings). Stages in solve order: for a
// module sweep estimation, prediction (absent without predicted objects:
// zeros), planning; decoupled estimation, prediction + planning; undirected
// one stage.
struct StepProfile {
  static constexpr int kStages = 3;
  double stage_ms[kStages] = {0, 0, 0};
  int stage_iterations[kStages] = {0, 0, 0};
  double preprocessor_ms = 0.0;  // summed over the stages
  double evaluation_ms = 0.0;    // residuals + Jacobians
  double linear_solver_ms = 0.0;
  // Linear-solver iterations (CG steps of the iterative solvers, 1 per LM
  // iteration for the direct ones) of the estimation stage (stage 0).
  int estimation_linear_iterations = 0;
};

struct BenchRunResult {
  int steps = 0;  // timed steps
  int failed_steps = 0;
  std::string first_failure;
  // Timed steps, in order: the whole cycle, Step and then
  // DynoJeppSystem::FinishPendingWork (a no-op without
  // DynoJeppConfig::defer_marginalization).
  std::vector<double> step_ms;
  // The same steps' Step alone: the command's latency.
  std::vector<double> latency_ms;
  std::vector<double> cpu_ms;          // the same steps' thread CPU time
  std::vector<double> solve_ms;        // the solve(s) within the step
  std::vector<double> marginalize_ms;  // the estimator's marginalisation
  std::vector<int> iterations;       // LM iterations (both stages, all rounds)
  std::vector<int> rejected;         // rejected LM steps
  std::vector<int> rounds;           // ceres::Solve calls
  std::vector<StepProfile> profile;  // the same steps
  double peak_rss_mb = 0.0;          // see RunInChild
  double start_rss_mb = 0.0;
  bool in_child = false;
};

// The DynoJeppConfig the benchmark uses for a scene and run options.
DynoJeppConfig BenchConfig(const BenchScene& scene,
                           const BenchRunOptions& options);

// Runs the frames through a fresh DynoJeppSystem in this process.
BenchRunResult RunBench(const BenchScene& scene,
                        const BenchRunOptions& options);

// RunBench in a forked child process; the child resets its peak-RSS counter
// (/proc/self/clear_refs "5") right after the fork, so peak_rss_mb is the
// child's peak resident set during the run, which includes the pages of the
// parent (scene, libraries) it touched (start_rss_mb is its resident set at
// the reset). Falls back to RunBench in-process (in_child = false,
// peak from getrusage) if fork fails.
// GNU OpenMP is not fork-safe: call it before anything in this process has
// run a solve with more than one OpenMP thread (SuiteSparse's CHOLMOD starts
// a team), or the child deadlocks in libgomp. dynojepp_bench re-executes
// itself with OMP_NUM_THREADS=1 for that reason.
BenchRunResult RunBenchInChild(const BenchScene& scene,
                               const BenchRunOptions& options);

// The text a child sends its parent (every field but in_child; doubles with
// 17 digits, so the round trip is exact) and its parser (false if malformed).
std::string SerializeBenchRunResult(const BenchRunResult& result);
bool ParseBenchRunResult(const std::string& text, BenchRunResult* result);

struct TimeSummary {
  double median = 0.0, p95 = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;
};
// Nearest-rank percentiles (p in [0, 1]) of the values; zeros when empty.
double Percentile(std::vector<double> values, double p);
TimeSummary Summarize(const std::vector<double>& values);

// Least-squares line y = a + b x. `exponent` is the slope of log y against
// log x over the points with x > 0 and y > 0 (NaN if fewer than two): the
// growth order (1 = linear).
struct LineFit {
  double intercept = 0.0;
  double slope = 0.0;
  double exponent = 0.0;
};
LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y);

// Nanoseconds per CostFunction::Evaluate with residuals and all Jacobians
// (thread CPU time over `reps` calls after a warm-up) of the point factors
// and the object smoothing factor, analytic (Create) and autodiff
// (CreateAutoDiff), at a random state.
struct FactorEvaluationTimes {
  double static_point_analytic_ns = 0.0;
  double static_point_autodiff_ns = 0.0;
  double hybrid_motion_analytic_ns = 0.0;
  double hybrid_motion_autodiff_ns = 0.0;
  double object_smoothing_analytic_ns = 0.0;
  double object_smoothing_autodiff_ns = 0.0;
  double odometry_analytic_ns = 0.0;
  double odometry_autodiff_ns = 0.0;
  double dynamic_obstacle_analytic_ns = 0.0;  // inside its hinge
  double dynamic_obstacle_autodiff_ns = 0.0;
  double unicycle_motion_analytic_ns = 0.0;
  double unicycle_motion_autodiff_ns = 0.0;
};
FactorEvaluationTimes TimeFactorEvaluations(int reps = 200000);

// Pins the calling process to one CPU (sched_setaffinity). False if it
// cannot.
bool PinToCpu(int cpu);
// The "model name" of /proc/cpuinfo (empty if unavailable).
std::string CpuModel();
// VmHWM / VmRSS of this process in MB (0 if unavailable).
double PeakRssMb();
double CurrentRssMb();

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_STEP_BENCHMARK_H_
