#include "dynojepp/eval/step_benchmark.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include "dynojepp/factors/dynamic_obstacle_factor.h"
#include "dynojepp/factors/hybrid_motion_factor.h"
#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/factors/odometry_factor.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/factors/unicycle_motion_factor.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/route_controller.h"

namespace dynojepp {
namespace {

// Corridor geometry (m): the map is 40 x 10 m, the corridor's centre line
// y = 5, its walls 0.3 m thick with faces at y = 2 and y = 8.
constexpr double kCentreY = 5.0;
constexpr double kStartX = 2.0;
constexpr double kGoalX = 36.0;

double ReadStatusMb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(key);
  while (std::getline(in, line)) {
    if (line.compare(0, n, key) == 0) {
      std::istringstream ss(line.substr(n));
      double kb = 0.0;
      ss >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

}  // namespace

std::string SerializeBenchRunResult(const BenchRunResult& r) {
  std::ostringstream os;
  os.precision(17);
  os << r.steps << ' ' << r.failed_steps << ' ' << r.peak_rss_mb << ' '
     << r.start_rss_mb << ' ' << r.step_ms.size() << '\n';
  for (size_t i = 0; i < r.step_ms.size(); ++i) {
    os << r.step_ms[i] << ' ' << r.latency_ms[i] << ' ' << r.cpu_ms[i] << ' '
       << r.solve_ms[i] << ' ' << r.marginalize_ms[i] << ' ' << r.iterations[i]
       << ' ' << r.rejected[i] << ' ' << r.rounds[i] << '\n';
  }
  os << r.profile.size() << '\n';
  for (const StepProfile& p : r.profile) {
    for (int s = 0; s < StepProfile::kStages; ++s)
      os << p.stage_ms[s] << ' ' << p.stage_iterations[s] << ' ';
    os << p.preprocessor_ms << ' ' << p.evaluation_ms << ' '
       << p.linear_solver_ms << ' ' << p.estimation_linear_iterations << '\n';
  }
  os << r.first_failure;
  return os.str();
}

bool ParseBenchRunResult(const std::string& text, BenchRunResult* r) {
  std::istringstream is(text);
  size_t n = 0;
  if (!(is >> r->steps >> r->failed_steps >> r->peak_rss_mb >>
        r->start_rss_mb >> n))
    return false;
  for (size_t i = 0; i < n; ++i) {
    double step, latency, cpu, solve, marg;
    int it, rej, rounds;
    if (!(is >> step >> latency >> cpu >> solve >> marg >> it >> rej >> rounds))
      return false;
    r->step_ms.push_back(step);
    r->latency_ms.push_back(latency);
    r->cpu_ms.push_back(cpu);
    r->solve_ms.push_back(solve);
    r->marginalize_ms.push_back(marg);
    r->iterations.push_back(it);
    r->rejected.push_back(rej);
    r->rounds.push_back(rounds);
  }
  size_t np = 0;
  if (!(is >> np)) return false;
  for (size_t i = 0; i < np; ++i) {
    StepProfile p;
    for (int s = 0; s < StepProfile::kStages; ++s) {
      if (!(is >> p.stage_ms[s] >> p.stage_iterations[s])) return false;
    }
    if (!(is >> p.preprocessor_ms >> p.evaluation_ms >> p.linear_solver_ms >>
          p.estimation_linear_iterations))
      return false;
    r->profile.push_back(p);
  }
  is.get();
  std::getline(is, r->first_failure, '\0');
  return true;
}

namespace {

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// ns per Evaluate of `cost` at `blocks`.
double EvaluateNs(const ceres::CostFunction& cost,
                  std::vector<std::vector<double>> blocks,
                  int reps) {
  std::vector<const double*> params;
  std::vector<std::vector<double>> jac;
  std::vector<double*> jac_ptrs;
  for (const auto& b : blocks) {
    params.push_back(b.data());
    jac.emplace_back(cost.num_residuals() * b.size());
  }
  for (auto& j : jac) jac_ptrs.push_back(j.data());
  std::vector<double> r(cost.num_residuals());
  double sink = 0.0;
  for (int i = 0; i < reps / 10; ++i) {
    cost.Evaluate(params.data(), r.data(), jac_ptrs.data());
    sink += r[0];
  }
  const double t0 = ThreadCpuSeconds();
  for (int i = 0; i < reps; ++i) {
    cost.Evaluate(params.data(), r.data(), jac_ptrs.data());
    sink += r[0] + jac[0][i % jac[0].size()];
  }
  const double t1 = ThreadCpuSeconds();
  volatile double keep = sink;
  (void)keep;
  return 1e9 * (t1 - t0) / reps;
}

}  // namespace

FactorEvaluationTimes TimeFactorEvaluations(int reps) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  auto pose = [&]() {
    Vector6d xi;
    for (int i = 0; i < 6; ++i) xi[i] = n(rng);
    std::vector<double> a(7);
    SE3d::Exp(xi).ToArray(a.data());
    return a;
  };
  const std::vector<double> X = pose(), H = pose();
  const std::vector<double> m = {n(rng), n(rng), n(rng)};
  const Eigen::Vector3d z(n(rng), n(rng), 3.0 + n(rng));
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(0, 1) = 0.3;
  S(1, 2) = -0.2;
  const SE3d L_e = SE3d::Exp(Vector6d::Constant(0.3));
  FactorEvaluationTimes t;
  std::unique_ptr<ceres::CostFunction> c;
  c.reset(StaticPointFactor::Create(z, S));
  t.static_point_analytic_ns = EvaluateNs(*c, {X, m}, reps);
  c.reset(StaticPointFactor::CreateAutoDiff(z, S));
  t.static_point_autodiff_ns = EvaluateNs(*c, {X, m}, reps);
  c.reset(HybridMotionFactor::Create(z, S, L_e));
  t.hybrid_motion_analytic_ns = EvaluateNs(*c, {X, H, m}, reps);
  c.reset(HybridMotionFactor::CreateAutoDiff(z, S, L_e));
  t.hybrid_motion_autodiff_ns = EvaluateNs(*c, {X, H, m}, reps);
  // Three random motions (the large-angle branch of J_r^{-1}).
  const std::vector<double> H1 = pose(), H2 = pose();
  Matrix6d S6 = Matrix6d::Identity();
  S6(0, 4) = 0.2;
  c.reset(ObjectSmoothingFactor::Create(L_e, S6));
  t.object_smoothing_analytic_ns = EvaluateNs(*c, {H, H1, H2}, reps);
  c.reset(ObjectSmoothingFactor::CreateAutoDiff(L_e, S6));
  t.object_smoothing_autodiff_ns = EvaluateNs(*c, {H, H1, H2}, reps);
  const SE3d Z =
      SE3d::FromArray(X.data()).inverse() * SE3d::FromArray(H.data());
  c.reset(OdometryFactor::Create(Z, S6));
  t.odometry_analytic_ns = EvaluateNs(*c, {X, H1}, reps);
  c.reset(OdometryFactor::CreateAutoDiff(Z, S6));
  t.odometry_autodiff_ns = EvaluateNs(*c, {X, H1}, reps);
  // A planned pose 0.2 m from the object's centre, inside d_ros = 1.
  const Eigen::Vector3d centre = SE3d::FromArray(H.data()) * L_e.translation();
  const std::vector<double> x = {centre.x() + 0.2, centre.y(), 0.1};
  c.reset(DynamicObstacleFactor::Create(L_e, 1.0, 3.0));
  t.dynamic_obstacle_analytic_ns = EvaluateNs(*c, {x, H}, reps);
  c.reset(DynamicObstacleFactor::CreateAutoDiff(L_e, 1.0, 3.0));
  t.dynamic_obstacle_autodiff_ns = EvaluateNs(*c, {x, H}, reps);
  const Vector5d info = (Vector5d() << 10, 10, 20, 5, 5).finished();
  const std::vector<double> x0 = {0.1, -0.2, 0.3}, x1 = {0.2, -0.15, 0.32},
                            v0 = {0.5, 0.1}, v1 = {0.52, 0.12}, a0 = {0.2, 0.1};
  c.reset(UnicycleMotionFactor::Create(0.1, info));
  t.unicycle_motion_analytic_ns = EvaluateNs(*c, {x0, x1, v0, v1, a0}, reps);
  c.reset(UnicycleMotionFactor::CreateAutoDiff(0.1, info));
  t.unicycle_motion_autodiff_ns = EvaluateNs(*c, {x0, x1, v0, v1, a0}, reps);
  return t;
}

BenchScene MakeBenchScene(const BenchSceneOptions& o) {
  if (o.frames < 1 || o.num_objects < 0 || o.num_objects > 8 ||
      !(o.landmark_spacing > 0.0) || !(o.ego_speed > 0.0)) {
    throw std::invalid_argument(
        "MakeBenchScene: frames >= 1, 0 <= num_objects <= 8, spacing > 0 and "
        "speed > 0");
  }
  BenchScene scene;
  scene.map = MakeEmptyGrid(40.0, 10.0, 0.05);
  FillRectangle(&scene.map, 0.0, kCentreY - 3.3, 40.0, kCentreY - 3.0);
  FillRectangle(&scene.map, 0.0, kCentreY + 3.0, 40.0, kCentreY + 3.3);

  sim::SimulatorConfig& c = scene.sim_config;
  c.max_steps = o.frames + 1;
  c.seed = o.seed;
  c.ego_start = {kStartX, kCentreY, 0.0};
  c.ego_goal = {kGoalX, kCentreY, 0.0};
  c.landmarks.spacing = o.landmark_spacing;
  for (int j = 0; j < o.num_objects; ++j) {
    sim::ObjectSpec spec;
    spec.id = j + 1;
    spec.radius = 0.3;
    spec.speed = o.ego_speed;
    // Bearing (deg) and distance (m) from the ego's start: distinct rays,
    // so no object hides another.
    static constexpr double kBearingDistance[8][2] = {{14, 4.0},
                                                      {-14, 4.0},
                                                      {30, 4.0},
                                                      {-30, 4.0},
                                                      {5, 7.0},
                                                      {-5, 7.0},
                                                      {42, 3.3},
                                                      {-42, 3.3}};
    const double b = kBearingDistance[j][0] * M_PI / 180.0;
    const double x = kStartX + kBearingDistance[j][1] * std::cos(b);
    const double y = kCentreY + kBearingDistance[j][1] * std::sin(b);
    spec.waypoints = {{x, y, 0.0}, {39.0, y, 0.0}};
    c.objects.push_back(spec);
  }

  sim::Simulator simulator(c, scene.map);
  sim::RouteController route(
      &simulator,
      {{kStartX, kCentreY, 0.0}, {kGoalX, kCentreY, 0.0}},
      o.ego_speed);
  double statics = 0.0, object_points = 0.0, objects_in_view = 0.0;
  while (static_cast<int>(scene.frames.size()) < o.frames &&
         simulator.status() == sim::EpisodeStatus::kRunning) {
    const sim::Frame& f = simulator.frame();
    scene.frames.push_back(f);
    statics += static_cast<double>(f.static_points.size());
    object_points += static_cast<double>(f.object_points.size());
    std::vector<int> ids;
    for (const auto& m : f.object_points) ids.push_back(m.object_id);
    std::sort(ids.begin(), ids.end());
    objects_in_view +=
        static_cast<double>(std::unique(ids.begin(), ids.end()) - ids.begin());
    simulator.Step(route.Compute(f));
  }
  const double n = static_cast<double>(scene.frames.size());
  scene.mean_static_points = statics / n;
  scene.mean_object_points = object_points / n;
  scene.mean_objects_in_view = objects_in_view / n;
  scene.end_status = sim::ToString(simulator.status());
  return scene;
}

DynoJeppConfig BenchConfig(const BenchScene& scene,
                           const BenchRunOptions& options) {
  DynoJeppConfig config =
      SimDynoJeppConfig(scene.sim_config, scene.map.resolution, options.flow);
  config.estimator.window_size = options.window;
  config.mpc.horizon = options.horizon;
  config.lookahead =
      0.8 * scene.sim_config.ego.max_speed * config.mpc.horizon * config.mpc.dt;
  if (options.tweak) options.tweak(&config);
  return config;
}

BenchRunResult RunBench(const BenchScene& scene,
                        const BenchRunOptions& options) {
  BenchRunResult result;
  const Esdf esdf(scene.map);
  const DynoJeppConfig config = BenchConfig(scene, options);
  DynoJeppSystem system(config, &esdf);
  const sim::SimulatorConfig& c = scene.sim_config;
  const Status goal =
      system.SetGoal(Eigen::Vector2d(c.ego_start.x, c.ego_start.y),
                     Eigen::Vector3d(c.ego_goal.x, c.ego_goal.y, 0.0));
  if (!goal.ok()) {
    result.first_failure = "SetGoal: " + goal.message();
    return result;
  }
  SimAdapterOptions adapter;
  adapter.depth_sigma = c.camera.depth_sigma;
  std::map<int64_t, double> radii;
  for (const sim::ObjectSpec& o : c.objects) radii[o.id] = o.radius;
  const int warmup = options.warmup > 0 ? options.warmup : options.window;
  for (size_t i = 0; i < scene.frames.size(); ++i) {
    StepInput input = StepInputFromSim(scene.frames[i], adapter);
    input.object_radii = radii;
    timespec c0, c1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    const StepResult r = system.Step(input);
    // What a robot runs after sending the command (defer_marginalization).
    FrameSummary pending;
    const auto p0 = std::chrono::steady_clock::now();
    const Status finished = system.FinishPendingWork(&pending);
    const double pending_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - p0)
            .count();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    if (static_cast<int>(i) < warmup) continue;
    ++result.steps;
    if (!r.ok || !finished.ok()) {
      ++result.failed_steps;
      if (result.first_failure.empty())
        result.first_failure =
            "step " + std::to_string(r.frame) + ": " +
            (r.ok ? "FinishPendingWork: " + finished.message() : r.reason);
    }
    result.step_ms.push_back(1e3 * (r.step_seconds + pending_seconds));
    result.latency_ms.push_back(1e3 * r.step_seconds);
    result.cpu_ms.push_back(1e3 * (c1.tv_sec - c0.tv_sec) +
                            1e-6 * (c1.tv_nsec - c0.tv_nsec));
    result.solve_ms.push_back(1e3 * r.solve_seconds);
    result.marginalize_ms.push_back(
        1e3 * (r.estimation.marginalize_seconds + pending.marginalize_seconds));
    result.iterations.push_back(r.iterations);
    result.rejected.push_back(r.rejected_steps);
    result.rounds.push_back(
        r.solve.rounds + (r.downstream_solve ? r.downstream_solve->rounds : 0));
    StepProfile p;
    // Stage slots: a module sweep without a prediction stage (no predicted
    // objects) leaves slot 1 empty.
    const bool skip_prediction = options.flow != FlowConfig::kUndirected &&
                                 options.flow != FlowConfig::kDecoupled &&
                                 r.stages.size() == 2 &&
                                 r.num_prediction_factors == 0;
    for (size_t s = 0; s < r.stages.size(); ++s) {
      const SolveReport& st = r.stages[s];
      const size_t slot = std::min<size_t>(
          skip_prediction && s >= 1 ? s + 1 : s, StepProfile::kStages - 1);
      p.stage_ms[slot] += 1e3 * st.time_seconds;
      p.stage_iterations[slot] += st.iterations;
      p.preprocessor_ms += 1e3 * st.preprocessor_seconds;
      p.evaluation_ms += 1e3 * (st.residual_seconds + st.jacobian_seconds);
      p.linear_solver_ms += 1e3 * st.linear_solver_seconds;
      if (slot == 0)
        p.estimation_linear_iterations += st.linear_solver_iterations;
    }
    result.profile.push_back(p);
  }
  return result;
}

BenchRunResult RunBenchInChild(const BenchScene& scene,
                               const BenchRunOptions& options) {
  std::fflush(stdout);
  std::fflush(stderr);
  int fds[2];
  if (pipe(fds) != 0) {
    BenchRunResult r = RunBench(scene, options);
    r.peak_rss_mb = PeakRssMb();
    return r;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    BenchRunResult r = RunBench(scene, options);
    r.peak_rss_mb = PeakRssMb();
    return r;
  }
  if (pid == 0) {
    close(fds[0]);
    {
      std::ofstream reset("/proc/self/clear_refs");
      reset << "5";
    }
    const double start = CurrentRssMb();
    BenchRunResult r = RunBench(scene, options);
    r.start_rss_mb = start;
    r.peak_rss_mb = PeakRssMb();
    const std::string text = SerializeBenchRunResult(r);
    size_t off = 0;
    while (off < text.size()) {
      const ssize_t w = write(fds[1], text.data() + off, text.size() - off);
      if (w <= 0) break;
      off += static_cast<size_t>(w);
    }
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof(buf))) > 0)
    text.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  BenchRunResult r;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
      !ParseBenchRunResult(text, &r)) {
    r = BenchRunResult();
    r.first_failure = "benchmark child process failed";
    return r;
  }
  r.in_child = true;
  return r;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least p of the values <= it.
  const double rank = std::ceil(std::clamp(p, 0.0, 1.0) * v.size());
  const size_t i = rank < 1.0 ? 0 : static_cast<size_t>(rank) - 1;
  return v[std::min(i, v.size() - 1)];
}

TimeSummary Summarize(const std::vector<double>& v) {
  TimeSummary s;
  if (v.empty()) return s;
  s.median = Percentile(v, 0.5);
  s.p95 = Percentile(v, 0.95);
  s.p99 = Percentile(v, 0.99);
  s.max = *std::max_element(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit fit;
  auto ls = [](const std::vector<double>& a,
               const std::vector<double>& b,
               double* intercept,
               double* slope) {
    const double n = static_cast<double>(a.size());
    double sa = 0, sb = 0, saa = 0, sab = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      sa += a[i];
      sb += b[i];
      saa += a[i] * a[i];
      sab += a[i] * b[i];
    }
    const double d = n * saa - sa * sa;
    if (a.size() < 2 || d == 0.0) {
      *slope = std::numeric_limits<double>::quiet_NaN();
      *intercept = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    *slope = (n * sab - sa * sb) / d;
    *intercept = (sb - *slope * sa) / n;
  };
  const size_t n = std::min(x.size(), y.size());
  ls(std::vector<double>(x.begin(), x.begin() + n),
     std::vector<double>(y.begin(), y.begin() + n),
     &fit.intercept,
     &fit.slope);
  std::vector<double> lx, ly;
  for (size_t i = 0; i < n; ++i) {
    if (x[i] > 0.0 && y[i] > 0.0) {
      lx.push_back(std::log(x[i]));
      ly.push_back(std::log(y[i]));
    }
  }
  double unused;
  ls(lx, ly, &unused, &fit.exponent);
  return fit;
}

bool PinToCpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return sched_setaffinity(0, sizeof(set), &set) == 0;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, 10, "model name") == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) {
        size_t b = colon + 1;
        while (b < line.size() && line[b] == ' ') ++b;
        return line.substr(b);
      }
    }
  }
  return "";
}

double PeakRssMb() {
  const double hwm = ReadStatusMb("VmHWM:");
  if (hwm > 0.0) return hwm;
  rusage u;
  if (getrusage(RUSAGE_SELF, &u) == 0)
    return static_cast<double>(u.ru_maxrss) / 1024.0;
  return 0.0;
}

double CurrentRssMb() { return ReadStatusMb("VmRSS:"); }

}  // namespace dynojepp
