// Measures the joint step's solve strategies (pipeline/dynojepp_system.h,
// SolveStrategy) on the same measurements: a closed-loop run of exp03
// (`directed`, module sweep) is recorded, then every (flow, strategy) pair
// replays its frames open loop next to an estimation-only run. Per pair:
// LM iterations and rejected steps per step, solve and step time (median /
// p95 / max), the largest difference of the estimates (ego and in-view
// objects) from estimation-only, and the final true cost of the step's
// problem (median). The protocol of test/pipeline/dynojepp_system_test.cc
// (landmarks every 1 m at two heights, window 10) unless --full_landmarks.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gflags/gflags.h"

DEFINE_string(scenario, "data/scenarios/exp03_head_on.yaml", "scenario file");
DEFINE_int32(steps, 100, "closed-loop steps recorded");
DEFINE_bool(tight, true, "tolerances 1e-15/1e-14/1e-13, 100 iterations");
DEFINE_bool(full_landmarks, false, "keep the scenario's landmarks");
DEFINE_string(flows, "directed,cooperative", "flows to replay");
DEFINE_string(strategies, "module_sweep,joint_lm", "strategies to replay");
DEFINE_int32(window, 10, "estimator window size");

namespace {

using namespace dynojepp;

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

void Tighten(ceres::Solver::Options* o) {
  o->function_tolerance = 1e-15;
  o->gradient_tolerance = 1e-14;
  o->parameter_tolerance = 1e-13;
  o->max_num_iterations = 100;
}

DynoJeppConfig Config(const sim::SimulatorConfig& sc,
                      double resolution,
                      FlowConfig flow,
                      SolveStrategy strategy) {
  DynoJeppConfig c = SimDynoJeppConfig(sc, resolution, flow);
  c.strategy = strategy;
  c.estimator.window_size = FLAGS_window;
  if (FLAGS_tight) {
    Tighten(&c.solver);
    Tighten(&c.estimator.solver);
  }
  return c;
}

double Distance(const SE3d& a, const SE3d& b) {
  return std::max((a.translation() - b.translation()).norm(),
                  a.rotation().angularDistance(b.rotation()));
}

struct Stats {
  double median = 0, p95 = 0, max = 0, mean = 0;
};
Stats Summarise(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p95 = v[std::min(v.size() - 1, static_cast<size_t>(0.95 * v.size()))];
  s.max = v.back();
  for (double x : v) s.mean += x / v.size();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  OccupancyGrid map;
  sim::Scenario scenario;
  try {
    scenario = sim::LoadScenario(FLAGS_scenario, &map);
  } catch (const ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  if (!FLAGS_full_landmarks) {
    scenario.config.landmarks.spacing = 1.0;
    scenario.config.landmarks.heights = {0.5, 1.3};
  }
  const Esdf esdf(map);
  const sim::SimulatorConfig& sc = scenario.config;
  std::map<int64_t, double> radii;
  for (const auto& o : sc.objects) radii[o.id] = o.radius;

  // The recorded closed loop.
  std::vector<sim::Frame> frames;
  {
    sim::Simulator simulator(sc, map);
    DynoJeppController controller(Config(sc,
                                         map.resolution,
                                         FlowConfig::kDirected,
                                         SolveStrategy::kModuleSweep),
                                  sc,
                                  &esdf);
    while (simulator.status() == sim::EpisodeStatus::kRunning &&
           static_cast<int>(frames.size()) < FLAGS_steps) {
      frames.push_back(simulator.frame());
      simulator.Step(controller.Compute(simulator.frame()));
    }
  }
  // Estimation only.
  std::vector<SE3d> ref_poses;
  std::vector<std::map<int64_t, SE3d>> ref_objects;
  {
    const DynoJeppConfig c = Config(
        sc, map.resolution, FlowConfig::kDirected, SolveStrategy::kModuleSweep);
    Estimator estimator(c.estimator);
    for (const sim::Frame& f : frames) {
      if (!estimator.AddFrame(StepInputFromSim(f).frame).ok()) return 1;
      ref_poses.push_back(estimator.Pose(f.k).value());
      std::map<int64_t, SE3d> objects;
      for (int64_t o : estimator.Objects()) {
        const Result<SE3d> L = estimator.ObjectPose(o, f.k);
        if (L.ok()) objects[o] = L.value();
      }
      ref_objects.push_back(objects);
    }
  }
  std::printf("%s, %zu steps, %s tolerances, window %d\n",
              scenario.name.c_str(),
              frames.size(),
              FLAGS_tight ? "tight" : "default",
              FLAGS_window);
  std::printf(
      "| flow | strategy | failed steps | iterations / step (mean, max) | "
      "rejected / step (mean, max) | solve ms median / p95 / max | step ms "
      "median | max est. diff | est. diff with objects | final cost "
      "median |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& flow_name : Split(FLAGS_flows)) {
    const auto flow = ParseFlowConfig(flow_name);
    if (!flow) {
      std::fprintf(stderr, "unknown flow %s\n", flow_name.c_str());
      return 1;
    }
    for (const std::string& strategy_name : Split(FLAGS_strategies)) {
      SolveStrategy strategy;
      if (strategy_name == "module_sweep") {
        strategy = SolveStrategy::kModuleSweep;
      } else if (strategy_name == "joint_lm") {
        strategy = SolveStrategy::kJointLM;
      } else {
        std::fprintf(stderr, "unknown strategy %s\n", strategy_name.c_str());
        return 1;
      }
      DynoJeppSystem system(Config(sc, map.resolution, *flow, strategy), &esdf);
      if (!system
               .SetGoal(Eigen::Vector2d(sc.ego_start.x, sc.ego_start.y),
                        Eigen::Vector3d(sc.ego_goal.x, sc.ego_goal.y, 0.0))
               .ok())
        return 1;
      std::vector<double> iters, rejected, solve_ms, step_ms, cost;
      double diff = 0.0, diff_objects = 0.0;
      int failed = 0;
      for (size_t k = 0; k < frames.size(); ++k) {
        StepInput in = StepInputFromSim(frames[k]);
        in.object_radii = radii;
        const StepResult r = system.Step(in);
        failed += !r.ok;
        iters.push_back(r.iterations);
        rejected.push_back(r.rejected_steps);
        solve_ms.push_back(1e3 * r.solve_seconds);
        step_ms.push_back(1e3 * r.step_seconds);
        const SolveReport& last =
            r.downstream_solve ? *r.downstream_solve : r.solve;
        cost.push_back(last.final_cost);
        double d = Distance(r.ego_pose, ref_poses[k]);
        for (const ObjectEstimate& o : r.objects) {
          if (!o.in_view) continue;
          auto it = ref_objects[k].find(o.object);
          if (it != ref_objects[k].end())
            d = std::max(d, Distance(o.L, it->second));
        }
        diff = std::max(diff, d);
        if (!r.predictions.empty()) diff_objects = std::max(diff_objects, d);
      }
      const Stats it = Summarise(iters), rj = Summarise(rejected),
                  so = Summarise(solve_ms), st = Summarise(step_ms),
                  co = Summarise(cost);
      std::printf(
          "| %s | %s | %d | %.1f, %.0f | %.1f, %.0f | %.1f / %.1f / %.1f | "
          "%.1f | %.2g | %.2g | %.6g |\n",
          flow_name.c_str(),
          strategy_name.c_str(),
          failed,
          it.mean,
          it.max,
          rj.mean,
          rj.max,
          so.median,
          so.p95,
          so.max,
          st.median,
          diff,
          diff_objects,
          co.median);
      std::fflush(stdout);
    }
  }
  return 0;
}
