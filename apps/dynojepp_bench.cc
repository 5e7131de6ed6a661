// The step benchmark of issue #8 (eval/step_benchmark.h): per-config step
// times on the reference scene (window 20, N = 30, three objects, ~300
// tracked points), then scaling sweeps of the directed step against N, the
// number of objects, the window length and the tracked points, with fitted
// slopes. Each run is a forked child (peak memory per run). Writes a
// markdown table to stdout (and --md) and one CSV row per run (--csv).
// Not a test: run it on a quiet machine and read the numbers.
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ceres/types.h"
#include "dynojepp/eval/step_benchmark.h"
#include "dynojepp/factors/jacobian_mode.h"
#include "gflags/gflags.h"

DEFINE_string(configs,
              "undirected,directed,decoupled,cooperative",
              "flow configs on the reference scene");
DEFINE_int32(timed_steps, 10, "timed steps per reference run");
DEFINE_int32(sweep_steps, 5, "timed steps per sweep run");
DEFINE_int32(window, 20, "reference window length");
DEFINE_int32(horizon, 30, "reference MPC horizon N");
DEFINE_int32(objects, 3, "reference number of objects");
DEFINE_double(spacing, 0.16, "reference static landmark spacing (m)");
DEFINE_string(sweeps, "N,objects,window,points", "sweeps to run");
DEFINE_bool(full, false, "the full sweep lists (slow)");
DEFINE_string(sweep_flow, "directed", "flow config of the sweeps");
DEFINE_int32(cpu, 1, "pin to this CPU (-1: no pinning)");
DEFINE_bool(child, true, "run each configuration in a forked child");
DEFINE_string(csv, "", "write the per-run CSV here");
DEFINE_string(md, "", "write the markdown report here too");
DEFINE_string(step_csv, "", "write every timed step of every run here");
DEFINE_int32(seed, 1, "scene seed");
DEFINE_int32(factor_reps,
             200000,
             "Evaluate calls per point-factor timing (0: skip)");
// Ablation knobs (applied to every run).
DEFINE_int32(max_iterations, -1, "LM iterations per solve (-1: default)");
DEFINE_int32(max_rounds, -1, "DirectedSolver rounds (-1: default)");
DEFINE_string(marginalization,
              "",
              "point marginalisation: blanket, tracks, drop (empty: default)");
DEFINE_string(linear_solver, "", "Ceres linear solver type (empty: default)");
DEFINE_string(
    sparse_library,
    "",
    "Ceres sparse linear algebra library: SUITE_SPARSE, EIGEN_SPARSE, "
    "CX_SPARSE (empty: default)");
DEFINE_double(function_tolerance, -1, "LM function tolerance (-1: default)");
DEFINE_string(
    ablations,
    "",
    "variants of the reference directed/decoupled runs, comma "
    "separated, each a '+'-joined list of: base, autodiff (autodiff "
    "Jacobians for the point and smoothing factors), blanket, tracks, drop "
    "(point marginalisation), roundsK (DirectedSolver max_rounds), "
    "itersK (LM iterations per solve), ftolX (LM function "
    "tolerance), dense / sparse (one prior / one per object), "
    "noalign (new frames from odometry / Umeyama, no alignment), "
    "alignpose / noalignmotions (EstimatorOptions::align_new_pose "
    "on / align_new_motions off), "
    "estitersK, preditersK, planitersK (stage iteration caps), "
    "estftolX, {est,pred,plan}ls_TYPE (stage linear solver, e.g. "
    "planls_dense_qr), prec_TYPE (preconditioner of the iterative "
    "solvers, e.g. prec_schur_jacobi), explicitschur "
    "(use_explicit_schur_complement), etaX (CG forcing "
    "sequence), gtolX (LM gradient tolerance), trrX (initial trust region "
    "radius), remtolX (the estimation stage's "
    "remaining_decrease_tolerance; remtol0: off), nomerge "
    "(Marginalizer::Options::merge_shared_blocks off), mergeconst "
    "(Marginalizer::Options::merged_cost_constant on, as before session "
    "20), "
    "nobatch (Marginalizer::Options::batched_point_elimination off), "
    "nostagger (EstimatorOptions::stagger_static_tracks off), nogate "
    "(EstimatorOptions::max_motion_init_rotation 0: no gate), "
    "estlinitersK (the estimation stage's max_linear_solver_iterations; "
    "estliniters0: the solver's), eststepsK (the estimation stage's "
    "max_successful_steps; eststeps0: no limit), objrefK "
    "(DynoJeppConfig::object_refinement_steps; objref0: none), "
    "plantrrX / esttrrX (the planning / estimation stage's initial "
    "trust region radius; 0: the solver's), eigensparse "
    "(EIGEN_SPARSE), jacobi / nojacobi (Ceres' Jacobi scaling on / "
    "off, with ceres; off is the default since session 10), fullstages "
    "(the "
    "downstream stages solved on the whole window, as before session "
    "11), native / ceres (DynoJeppConfig::native_estimation on / off: "
    "the estimation stage by SchurLmSolve or ceres::Solve; on is the "
    "default since session 12), ceresdown (native_downstream off: the "
    "downstream stages by ceres::Solve; SchurLm is the default since "
    "session 13), nochain / chain (DynoJeppConfig::chain_preconditioner "
    "off / on: JACOBI as Ceres, the default, or each object's motions "
    "preconditioned together, session 23), defer "
    "(DynoJeppConfig::defer_marginalization: the marginalisation after the "
    "command, by FinishPendingWork; the step is then the whole cycle and the "
    "command latency Step alone, session 24), truecost "
    "(Problem::Evaluate for every stage's "
    "initial and final cost), nocaps (no stage overrides), old (dense + "
    "nocaps: the defaults before session 3), refmarg (the "
    "marginaliser's eigen/autodiff reference paths)");
DEFINE_string(ablation_flows, "directed,decoupled", "configs of the ablations");
DEFINE_string(variant,
              "",
              "an ablation variant applied to every run (reference configs, "
              "sweeps), e.g. old or dense");

namespace {

using dynojepp::BenchRunOptions;
using dynojepp::BenchRunResult;
using dynojepp::BenchScene;
using dynojepp::BenchSceneOptions;

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

void Tweak(dynojepp::DynoJeppConfig* c) {
  if (FLAGS_max_iterations >= 0)
    c->solver.max_num_iterations = FLAGS_max_iterations;
  if (FLAGS_max_rounds > 0) c->max_rounds = FLAGS_max_rounds;
  if (FLAGS_marginalization == "blanket")
    c->estimator.point_marginalization =
        dynojepp::PointMarginalization::kMarkovBlanket;
  else if (FLAGS_marginalization == "tracks")
    c->estimator.point_marginalization =
        dynojepp::PointMarginalization::kMarginalizeTracks;
  else if (FLAGS_marginalization == "drop")
    c->estimator.point_marginalization =
        dynojepp::PointMarginalization::kDropObservations;
  if (!FLAGS_sparse_library.empty()) {
    ceres::StringToSparseLinearAlgebraLibraryType(
        FLAGS_sparse_library, &c->solver.sparse_linear_algebra_library_type);
  }
  if (FLAGS_function_tolerance > 0)
    c->solver.function_tolerance = FLAGS_function_tolerance;
  if (!FLAGS_linear_solver.empty()) {
    ceres::StringToLinearSolverType(FLAGS_linear_solver,
                                    &c->solver.linear_solver_type);
  }
}

// Applies one ablation variant ("tracks+rounds2") on top of Tweak().
bool ApplyVariant(const std::string& variant, dynojepp::DynoJeppConfig* c) {
  std::stringstream ss(variant);
  std::string part;
  while (std::getline(ss, part, '+')) {
    if (part == "base") continue;
    if (part == "autodiff") {
      dynojepp::SetUseAnalyticJacobians(false);
    } else if (part == "refmarg") {  // eigen/autodiff marginaliser paths
      c->estimator.marginalizer.reference_factorizations = true;
    } else if (part == "blanket") {
      c->estimator.point_marginalization =
          dynojepp::PointMarginalization::kMarkovBlanket;
    } else if (part == "tracks") {
      c->estimator.point_marginalization =
          dynojepp::PointMarginalization::kMarginalizeTracks;
    } else if (part == "drop") {
      c->estimator.point_marginalization =
          dynojepp::PointMarginalization::kDropObservations;
    } else if (part == "dense") {
      c->estimator.object_priors = dynojepp::ObjectPriors::kJoint;
    } else if (part == "sparse") {
      c->estimator.object_priors = dynojepp::ObjectPriors::kShared;
    } else if (part == "conditioned") {
      c->estimator.object_priors = dynojepp::ObjectPriors::kConditioned;
    } else if (part == "noalign") {
      c->estimator.align_new_pose = false;
      c->estimator.align_new_motions = false;
    } else if (part == "alignpose") {
      c->estimator.align_new_pose = true;
    } else if (part == "noalignmotions") {
      c->estimator.align_new_motions = false;
    } else if (part == "nocaps") {
      c->estimation_stage = {};
      c->prediction_stage = {};
      c->planning_stage = {};
    } else if (part == "old") {  // the defaults before issue 8's session 3
      c->estimator.object_priors = dynojepp::ObjectPriors::kJoint;
      c->solver.jacobi_scaling = true;
      c->downstream_subproblems = false;
      c->native_estimation = false;
      c->native_downstream = false;
      c->estimation_stage = {};
      c->prediction_stage = {};
      c->planning_stage = {};
    } else if (part.rfind("estiters", 0) == 0) {
      c->estimation_stage.max_num_iterations = std::stoi(part.substr(8));
    } else if (part.rfind("prediters", 0) == 0) {
      c->prediction_stage.max_num_iterations = std::stoi(part.substr(9));
    } else if (part.rfind("planiters", 0) == 0) {
      c->planning_stage.max_num_iterations = std::stoi(part.substr(9));
    } else if (part.rfind("estftol", 0) == 0) {
      c->estimation_stage.function_tolerance = std::stod(part.substr(7));
    } else if (part.rfind("planls_", 0) == 0 || part.rfind("predls_", 0) == 0 ||
               part.rfind("estls_", 0) == 0) {
      const size_t u = part.find('_');
      std::string name = part.substr(u + 1);
      for (char& ch : name) ch = static_cast<char>(std::toupper(ch));
      ceres::LinearSolverType type;
      if (!ceres::StringToLinearSolverType(name, &type)) return false;
      (part[0] == 'e'   ? c->estimation_stage
       : part[1] == 'l' ? c->planning_stage
                        : c->prediction_stage)
          .linear_solver = type;
    } else if (part.rfind("prec_", 0) == 0) {
      // Preconditioner of the iterative linear solvers (prec_schur_jacobi).
      std::string name = part.substr(5);
      for (char& ch : name) ch = static_cast<char>(std::toupper(ch));
      if (!ceres::StringToPreconditionerType(name,
                                             &c->solver.preconditioner_type)) {
        return false;
      }
    } else if (part.rfind("remtol", 0) == 0) {
      c->estimation_stage.remaining_decrease_tolerance =
          std::stod(part.substr(6));
    } else if (part == "nomerge") {
      c->estimator.marginalizer.merge_shared_blocks = false;
    } else if (part == "mergeconst") {
      c->estimator.marginalizer.merged_cost_constant = true;
    } else if (part.rfind("esttrr", 0) == 0) {
      c->estimation_stage.initial_trust_region_radius =
          std::stod(part.substr(6));
    } else if (part == "nobatch") {
      c->estimator.marginalizer.batched_point_elimination = false;
    } else if (part.rfind("objref", 0) == 0) {
      c->object_refinement_steps = std::stoi(part.substr(6));
    } else if (part.rfind("eststeps", 0) == 0) {
      c->estimation_stage.max_successful_steps = std::stoi(part.substr(8));
    } else if (part.rfind("estliniters", 0) == 0) {
      c->estimation_stage.max_linear_solver_iterations =
          std::stoi(part.substr(11));
    } else if (part == "nostagger") {
      c->estimator.stagger_static_tracks = false;
    } else if (part == "nogate") {
      c->estimator.max_motion_init_rotation = 0.0;
    } else if (part.rfind("plantrr", 0) == 0) {
      c->planning_stage.initial_trust_region_radius = std::stod(part.substr(7));
    } else if (part.rfind("trr", 0) == 0) {
      c->solver.initial_trust_region_radius = std::stod(part.substr(3));
    } else if (part == "explicitschur") {
      c->solver.use_explicit_schur_complement = true;
    } else if (part.rfind("eta", 0) == 0) {
      c->solver.eta = std::stod(part.substr(3));
    } else if (part == "eigensparse") {
      c->solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    } else if (part.rfind("gtol", 0) == 0) {
      c->solver.gradient_tolerance = std::stod(part.substr(4));
    } else if (part == "truecost") {
      c->evaluate_true_costs = true;
    } else if (part == "nojacobi") {
      c->solver.jacobi_scaling = false;
    } else if (part == "jacobi") {
      c->solver.jacobi_scaling = true;
    } else if (part == "fullstages") {
      c->downstream_subproblems = false;
    } else if (part == "native") {
      c->native_estimation = true;
    } else if (part == "ceres") {
      c->native_estimation = false;
    } else if (part == "ceresdown") {
      c->native_downstream = false;
    } else if (part == "nochain") {
      c->chain_preconditioner = false;
    } else if (part == "chain") {
      c->chain_preconditioner = true;
    } else if (part == "defer") {
      c->defer_marginalization = true;
    } else if (part.rfind("rounds", 0) == 0) {
      c->max_rounds = std::stoi(part.substr(6));
    } else if (part.rfind("ftol", 0) == 0) {
      c->solver.function_tolerance = std::stod(part.substr(4));
    } else if (part.rfind("iters", 0) == 0) {
      c->solver.max_num_iterations = std::stoi(part.substr(5));
    } else {
      return false;
    }
  }
  return true;
}

struct Row {
  std::string group, label, flow;
  int window = 0, horizon = 0, objects = 0;
  double spacing = 0.0, static_pts = 0.0, object_pts = 0.0;
  BenchRunResult r;
};

double Mean(const std::vector<int>& v) {
  double s = 0.0;
  for (int x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

Row RunRow(const std::string& group,
           const std::string& label,
           const std::string& flow,
           int window,
           int horizon,
           int objects,
           double spacing,
           int timed_steps,
           const std::string& variant = "") {
  BenchSceneOptions so;
  so.frames = window + timed_steps;
  so.num_objects = objects;
  so.landmark_spacing = spacing;
  so.seed = static_cast<uint32_t>(FLAGS_seed);
  const BenchScene scene = dynojepp::MakeBenchScene(so);
  BenchRunOptions ro;
  ro.flow = *dynojepp::ParseFlowConfig(flow);
  ro.window = window;
  ro.horizon = horizon;
  ro.tweak = [variant](dynojepp::DynoJeppConfig* c) {
    Tweak(c);
    if (!FLAGS_variant.empty()) ApplyVariant(FLAGS_variant, c);
    ApplyVariant(variant, c);
  };
  Row row;
  row.group = group;
  row.label = label;
  row.flow = flow;
  row.window = window;
  row.horizon = horizon;
  row.objects = objects;
  row.spacing = spacing;
  row.static_pts = scene.mean_static_points;
  row.object_pts = scene.mean_object_points;
  row.r = FLAGS_child ? dynojepp::RunBenchInChild(scene, ro)
                      : dynojepp::RunBench(scene, ro);
  if (!FLAGS_child) row.r.peak_rss_mb = dynojepp::PeakRssMb();
  dynojepp::SetUseAnalyticJacobians(true);
  const auto s = dynojepp::Summarize(row.r.step_ms);
  std::fprintf(stderr,
               "  %-8s %-12s %-11s median %8.2f ms p99 %8.2f ms, CPU median "
               "%8.2f ms, %.1f iterations, %.1f rounds (%d steps, %d "
               "failed)%s\n",
               group.c_str(),
               label.c_str(),
               flow.c_str(),
               s.median,
               s.p99,
               dynojepp::Percentile(row.r.cpu_ms, 0.5),
               Mean(row.r.iterations),
               Mean(row.r.rounds),
               row.r.steps,
               row.r.failed_steps,
               row.r.first_failure.empty()
                   ? ""
                   : (" first failure: " + row.r.first_failure).c_str());
  return row;
}

std::string TableHeader() {
  return "| run | flow | W | N | obj | pts/frame (static+obj) | median ms | "
         "p95 ms | p99 ms | max ms | CPU med ms | CPU p99 ms | solve med ms | "
         "marg med ms | iters | "
         "rejected | rounds | failed | peak RSS MB |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
         "---|---|---|\n";
}

std::string TableRow(const Row& row) {
  const auto s = dynojepp::Summarize(row.r.step_ms);
  const auto c = dynojepp::Summarize(row.r.cpu_ms);
  char buf[512];
  std::snprintf(
      buf,
      sizeof(buf),
      "| %s | %s | %d | %d | %d | %.0f (%.0f+%.0f) | %.2f | %.2f | "
      "%.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.1f | %.1f | %.1f | %d/%d | "
      "%.0f |\n",
      row.label.c_str(),
      row.flow.c_str(),
      row.window,
      row.horizon,
      row.objects,
      row.static_pts + row.object_pts,
      row.static_pts,
      row.object_pts,
      s.median,
      s.p95,
      s.p99,
      s.max,
      c.median,
      c.p99,
      dynojepp::Percentile(row.r.solve_ms, 0.5),
      dynojepp::Percentile(row.r.marginalize_ms, 0.5),
      Mean(row.r.iterations),
      Mean(row.r.rejected),
      Mean(row.r.rounds),
      row.r.failed_steps,
      row.r.steps,
      row.r.peak_rss_mb);
  return buf;
}

std::string ProfileHeader() {
  return "| run | flow | step ms | estimation ms (iters) | prediction ms "
         "(iters) | planning ms (iters) | Ceres preprocess ms | evaluate ms | "
         "linear solver ms (estimation CG iters) | marginalise ms | rest of "
         "step ms | command latency ms |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
}

// Medians per step of the profile (wall clock).
std::string ProfileRow(const Row& row) {
  const auto& pr = row.r.profile;
  auto med = [&](auto get) {
    std::vector<double> v;
    for (const auto& p : pr) v.push_back(get(p));
    return dynojepp::Percentile(v, 0.5);
  };
  using P = dynojepp::StepProfile;
  std::vector<double> rest;
  for (size_t i = 0; i < pr.size() && i < row.r.step_ms.size(); ++i)
    rest.push_back(row.r.step_ms[i] - row.r.solve_ms[i] -
                   row.r.marginalize_ms[i]);
  char buf[512];
  std::snprintf(
      buf,
      sizeof(buf),
      "| %s | %s | %.2f | %.2f (%.0f) | %.2f (%.0f) | %.2f (%.0f) | "
      "%.2f | %.2f | %.2f (%.0f) | %.2f | %.2f | %.2f |\n",
      row.label.c_str(),
      row.flow.c_str(),
      dynojepp::Percentile(row.r.step_ms, 0.5),
      med([](const P& p) { return p.stage_ms[0]; }),
      med([](const P& p) { return double(p.stage_iterations[0]); }),
      med([](const P& p) { return p.stage_ms[1]; }),
      med([](const P& p) { return double(p.stage_iterations[1]); }),
      med([](const P& p) { return p.stage_ms[2]; }),
      med([](const P& p) { return double(p.stage_iterations[2]); }),
      med([](const P& p) { return p.preprocessor_ms; }),
      med([](const P& p) { return p.evaluation_ms; }),
      med([](const P& p) { return p.linear_solver_ms; }),
      med([](const P& p) { return double(p.estimation_linear_iterations); }),
      dynojepp::Percentile(row.r.marginalize_ms, 0.5),
      dynojepp::Percentile(rest, 0.5),
      dynojepp::Percentile(row.r.latency_ms, 0.5));
  return buf;
}

std::string CsvHeader() {
  return "group,label,flow,window,horizon,objects,spacing,static_points,"
         "object_points,steps,failed,median_ms,p95_ms,p99_ms,max_ms,mean_ms,"
         "cpu_median_ms,cpu_p99_ms,"
         "solve_median_ms,marginalize_median_ms,mean_iterations,mean_rejected,"
         "mean_rounds,peak_rss_mb,start_rss_mb,in_child,latency_median_ms,"
         "latency_p99_ms\n";
}

std::string CsvRow(const Row& row) {
  const auto s = dynojepp::Summarize(row.r.step_ms);
  char buf[512];
  std::snprintf(buf,
                sizeof(buf),
                "%s,%s,%s,%d,%d,%d,%.3f,%.1f,%.1f,%d,%d,%.3f,%.3f,%.3f,%.3f,"
                "%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%.2f,%.1f,%.1f,%d,%.3f,"
                "%.3f\n",
                row.group.c_str(),
                row.label.c_str(),
                row.flow.c_str(),
                row.window,
                row.horizon,
                row.objects,
                row.spacing,
                row.static_pts,
                row.object_pts,
                row.r.steps,
                row.r.failed_steps,
                s.median,
                s.p95,
                s.p99,
                s.max,
                s.mean,
                dynojepp::Summarize(row.r.cpu_ms).median,
                dynojepp::Summarize(row.r.cpu_ms).p99,
                dynojepp::Percentile(row.r.solve_ms, 0.5),
                dynojepp::Percentile(row.r.marginalize_ms, 0.5),
                Mean(row.r.iterations),
                Mean(row.r.rejected),
                Mean(row.r.rounds),
                row.r.peak_rss_mb,
                row.r.start_rss_mb,
                row.r.in_child ? 1 : 0,
                dynojepp::Percentile(row.r.latency_ms, 0.5),
                dynojepp::Percentile(row.r.latency_ms, 0.99));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  // One core: no OpenMP worker threads in the sparse linear algebra
  // (SuiteSparse). libgomp reads OMP_NUM_THREADS when it is loaded, before
  // main, so set it and re-execute once.
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    setenv("OMP_NUM_THREADS", "1", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: carry on
  }
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  std::ostringstream md;
  const bool pinned = FLAGS_cpu >= 0 && dynojepp::PinToCpu(FLAGS_cpu);
  md << "# dynojepp_bench\n\nCPU: " << dynojepp::CpuModel() << "; "
     << (pinned ? "pinned to CPU " + std::to_string(FLAGS_cpu)
                : std::string("not pinned"))
     << "; one solver thread, OMP_NUM_THREADS="
     << std::getenv("OMP_NUM_THREADS")
     << ". Times: wall clock of DynoJeppSystem::Step, "
        "open loop on identical simulator frames, after the window is full. "
        "Peak RSS: "
     << (FLAGS_child ? "VmHWM of the run's forked child (reset at the fork; "
                       "includes the parent pages it touched)"
                     : "VmHWM of the whole process so far")
     << ".\n";
  {
    std::ifstream la("/proc/loadavg");
    std::string l;
    std::getline(la, l);
    md << "Load average at start: " << l << "\n\n";
  }
  std::vector<Row> rows;
  {
    dynojepp::DynoJeppConfig probe;
    if (!FLAGS_variant.empty() && !ApplyVariant(FLAGS_variant, &probe)) {
      std::fprintf(stderr, "unknown variant %s\n", FLAGS_variant.c_str());
      return 1;
    }
    if (!FLAGS_variant.empty())
      md << "Variant applied to every run: " << FLAGS_variant << "\n\n";
  }

  if (FLAGS_factor_reps > 0) {
    const dynojepp::FactorEvaluationTimes t =
        dynojepp::TimeFactorEvaluations(FLAGS_factor_reps);
    const struct {
      const char* name;
      double analytic, autodiff;
    } factors[] = {
        {"static point",
         t.static_point_analytic_ns,
         t.static_point_autodiff_ns},
        {"hybrid motion",
         t.hybrid_motion_analytic_ns,
         t.hybrid_motion_autodiff_ns},
        {"object smoothing",
         t.object_smoothing_analytic_ns,
         t.object_smoothing_autodiff_ns},
        {"odometry", t.odometry_analytic_ns, t.odometry_autodiff_ns},
        {"dynamic obstacle (in its hinge)",
         t.dynamic_obstacle_analytic_ns,
         t.dynamic_obstacle_autodiff_ns},
        {"unicycle motion",
         t.unicycle_motion_analytic_ns,
         t.unicycle_motion_autodiff_ns},
    };
    md << "## Analytic factors: one Evaluate with all Jacobians (CPU ns)\n\n"
          "| factor | analytic | autodiff | autodiff / analytic |\n"
          "|---|---|---|---|\n";
    for (const auto& f : factors) {
      char buf[160];
      std::snprintf(buf,
                    sizeof(buf),
                    "| %s | %.0f | %.0f | %.2f |\n",
                    f.name,
                    f.analytic,
                    f.autodiff,
                    f.autodiff / f.analytic);
      md << buf;
    }
    md << "\n";
  }

  // Reference scene, every config.
  std::fprintf(stderr, "reference scene\n");
  for (const std::string& flow : Split(FLAGS_configs)) {
    if (!dynojepp::ParseFlowConfig(flow)) {
      std::fprintf(stderr, "unknown config %s\n", flow.c_str());
      return 1;
    }
    rows.push_back(RunRow("reference",
                          "reference",
                          flow,
                          FLAGS_window,
                          FLAGS_horizon,
                          FLAGS_objects,
                          FLAGS_spacing,
                          FLAGS_timed_steps));
  }
  if (!rows.empty()) md << "## Reference scene\n\n" << TableHeader();
  for (const Row& r : rows) md << TableRow(r);
  if (!rows.empty()) {
    md << "\nWhere the time goes (medians per step, wall clock ms; stage "
          "times include Ceres' own overhead):\n\n"
       << ProfileHeader();
    for (const Row& r : rows) md << ProfileRow(r);
  }
  {
    double directed = 0, decoupled = 0;
    for (const Row& r : rows) {
      if (r.flow == "directed")
        directed = dynojepp::Percentile(r.r.step_ms, 0.5);
      if (r.flow == "decoupled")
        decoupled = dynojepp::Percentile(r.r.step_ms, 0.5);
    }
    if (directed > 0 && decoupled > 0) {
      char buf[200];
      std::snprintf(buf,
                    sizeof(buf),
                    "\nDirected / decoupled median step time: %.2f "
                    "(target <= 1).\n",
                    directed / decoupled);
      md << buf;
    }
  }

  // Ablations: variants of the reference runs, in this one run.
  if (!FLAGS_ablations.empty()) {
    std::fprintf(stderr, "ablations\n");
    std::vector<Row> arows;
    for (const std::string& v : Split(FLAGS_ablations)) {
      dynojepp::DynoJeppConfig probe;
      if (!ApplyVariant(v, &probe)) {
        std::fprintf(stderr, "unknown ablation %s\n", v.c_str());
        return 1;
      }
      dynojepp::SetUseAnalyticJacobians(true);
      for (const std::string& flow : Split(FLAGS_ablation_flows)) {
        Row row = RunRow("ablation",
                         v,
                         flow,
                         FLAGS_window,
                         FLAGS_horizon,
                         FLAGS_objects,
                         FLAGS_spacing,
                         FLAGS_timed_steps,
                         v);
        arows.push_back(row);
        rows.push_back(row);
      }
    }
    md << "\n## Ablations (reference scene; run = variant)\n\n"
       << TableHeader();
    for (const Row& r : arows) md << TableRow(r);
    md << "\n" << ProfileHeader();
    for (const Row& r : arows) md << ProfileRow(r);
  }

  // Sweeps.
  const std::string sflow = FLAGS_sweep_flow;
  struct Sweep {
    std::string name;
    std::vector<double> values;
  };
  std::vector<Sweep> sweeps;
  for (const std::string& s : Split(FLAGS_sweeps)) {
    if (s == "N")
      sweeps.push_back({s,
                        FLAGS_full ? std::vector<double>{10, 20, 30, 40, 50, 60}
                                   : std::vector<double>{10, 30, 60}});
    else if (s == "objects")
      sweeps.push_back({s,
                        FLAGS_full
                            ? std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8}
                            : std::vector<double>{0, 1, 3}});
    else if (s == "window")
      sweeps.push_back({s,
                        FLAGS_full ? std::vector<double>{5, 10, 20, 30, 40}
                                   : std::vector<double>{5, 10, 20}});
    else if (s == "points")
      sweeps.push_back(
          {s,
           FLAGS_full ? std::vector<double>{1.0, 0.5, 0.32, 0.16, 0.11, 0.08}
                      : std::vector<double>{0.5, 0.16, 0.08}});
    else {
      std::fprintf(stderr, "unknown sweep %s\n", s.c_str());
      return 1;
    }
  }
  for (const Sweep& sw : sweeps) {
    std::fprintf(stderr, "sweep %s\n", sw.name.c_str());
    std::vector<Row> srows;
    std::vector<double> xs, ys, ycpu;
    for (double v : sw.values) {
      int w = FLAGS_window, n = FLAGS_horizon, o = FLAGS_objects;
      double sp = FLAGS_spacing;
      if (sw.name == "N") n = static_cast<int>(v);
      if (sw.name == "objects") o = static_cast<int>(v);
      if (sw.name == "window") w = static_cast<int>(v);
      if (sw.name == "points") sp = v;
      char label[64];
      std::snprintf(label, sizeof(label), "%s=%g", sw.name.c_str(), v);
      // The reference point of a sweep is the reference run (same scene
      // and config, more timed steps) when that was run.
      const Row* ref = nullptr;
      for (const Row& r : rows) {
        if (r.group == "reference" && r.flow == sflow && r.window == w &&
            r.horizon == n && r.objects == o && r.spacing == sp)
          ref = &r;
      }
      Row row = ref != nullptr ? *ref
                               : RunRow("sweep_" + sw.name,
                                        label,
                                        sflow,
                                        w,
                                        n,
                                        o,
                                        sp,
                                        FLAGS_sweep_steps);
      if (ref != nullptr) {
        row.group = "sweep_" + sw.name;
        row.label = std::string(label) + " (reference run)";
      }
      xs.push_back(sw.name == "points" ? row.static_pts + row.object_pts : v);
      ys.push_back(dynojepp::Percentile(row.r.step_ms, 0.5));
      ycpu.push_back(dynojepp::Percentile(row.r.cpu_ms, 0.5));
      srows.push_back(row);
      rows.push_back(row);
    }
    md << "\n## Sweep: " << sw.name << " (" << sflow << ")\n\n"
       << TableHeader();
    for (const Row& r : srows) md << TableRow(r);
    const dynojepp::LineFit fit = dynojepp::FitLine(xs, ys);
    char buf[300];
    std::snprintf(
        buf,
        sizeof(buf),
        "\nFit of the median step time against %s: %.3f ms + %.3f "
        "ms per unit; log-log exponent %.2f (1 = linear growth).\n",
        sw.name == "points" ? "tracked points per frame" : sw.name.c_str(),
        fit.intercept,
        fit.slope,
        fit.exponent);
    md << buf;
  }

  std::printf("%s", md.str().c_str());
  if (!FLAGS_md.empty()) std::ofstream(FLAGS_md) << md.str();
  if (!FLAGS_csv.empty()) {
    std::ofstream csv(FLAGS_csv);
    csv << CsvHeader();
    for (const Row& r : rows) csv << CsvRow(r);
  }
  if (!FLAGS_step_csv.empty()) {
    // One line per timed step (what the medians and p99 above are over).
    std::ofstream csv(FLAGS_step_csv);
    csv << "group,label,flow,step,wall_ms,cpu_ms,solve_ms,marginalize_ms,"
           "iterations,rejected,rounds,estimation_ms,estimation_iterations,"
           "prediction_ms,planning_ms,preprocess_ms,evaluate_ms,"
           "linear_solver_ms,estimation_linear_iterations,latency_ms\n";
    for (const Row& row : rows) {
      const BenchRunResult& r = row.r;
      for (size_t i = 0; i < r.step_ms.size(); ++i) {
        const dynojepp::StepProfile& p = r.profile[i];
        csv << row.group << "," << row.label << "," << row.flow << "," << i
            << "," << r.step_ms[i] << "," << r.cpu_ms[i] << "," << r.solve_ms[i]
            << "," << r.marginalize_ms[i] << "," << r.iterations[i] << ","
            << r.rejected[i] << "," << r.rounds[i] << "," << p.stage_ms[0]
            << "," << p.stage_iterations[0] << "," << p.stage_ms[1] << ","
            << p.stage_ms[2] << "," << p.preprocessor_ms << ","
            << p.evaluation_ms << "," << p.linear_solver_ms << ","
            << p.estimation_linear_iterations << "," << r.latency_ms[i] << "\n";
      }
    }
  }
  return 0;
}
