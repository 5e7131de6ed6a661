// Runs DynoJEPP (the joint step, pipeline/dynojepp_system.h) closed loop on
// one scenario and prints the outcome, the distance to the objects, the
// estimation error and the per-step solve times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gflags/gflags.h"

DEFINE_string(scenario, "data/scenarios/exp03_head_on.yaml", "scenario file");
DEFINE_string(flow, "directed", "undirected, directed, decoupled, cooperative");
DEFINE_double(cooperation_weight, 0.1, "C-DynoJEPP cooperation weight");
DEFINE_int32(max_steps, 0, "override the scenario's max_steps (0: keep)");
DEFINE_bool(verbose, false, "print every step");
DEFINE_bool(markov_blanket, false, "marginalise with the exact Markov blanket");
DEFINE_int32(max_rounds, -1, "DirectedSolver rounds (-1: the config default)");
DEFINE_int32(max_iterations, -1, "LM iterations per round (-1: default)");
DEFINE_string(strategy, "module_sweep", "module_sweep or joint_lm");

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp;
  const auto flow = ParseFlowConfig(FLAGS_flow);
  if (!flow) {
    std::fprintf(stderr, "unknown --flow %s\n", FLAGS_flow.c_str());
    return 1;
  }
  OccupancyGrid map;
  sim::Scenario scenario;
  try {
    scenario = sim::LoadScenario(FLAGS_scenario, &map);
  } catch (const ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  if (FLAGS_max_steps > 0) scenario.config.max_steps = FLAGS_max_steps;
  const Esdf esdf(map);
  DynoJeppConfig config =
      SimDynoJeppConfig(scenario.config, map.resolution, *flow);
  config.cooperation_weight = FLAGS_cooperation_weight;
  if (FLAGS_strategy == "joint_lm") {
    config.strategy = SolveStrategy::kJointLM;
  } else if (FLAGS_strategy != "module_sweep") {
    std::fprintf(stderr, "unknown --strategy %s\n", FLAGS_strategy.c_str());
    return 1;
  }
  if (FLAGS_markov_blanket)
    config.estimator.point_marginalization =
        PointMarginalization::kMarkovBlanket;
  if (FLAGS_max_rounds > 0) config.max_rounds = FLAGS_max_rounds;
  if (FLAGS_max_iterations >= 0)
    config.solver.max_num_iterations = FLAGS_max_iterations;
  sim::Simulator simulator(scenario.config, map);
  DynoJeppController controller(config, scenario.config, &esdf);
  std::vector<double> solve_ms, step_ms;
  int failures = 0, iterations = 0, rejected = 0;
  double ate2 = 0.0;
  int n = 0;
  std::string first_failure;
  while (simulator.status() == sim::EpisodeStatus::kRunning) {
    simulator.Step(controller.Compute(simulator.frame()));
    const StepResult& r = controller.results().back();
    solve_ms.push_back(1e3 * r.solve_seconds);
    step_ms.push_back(1e3 * r.step_seconds);
    iterations += r.iterations;
    rejected += r.rejected_steps;
    if (!r.ok) {
      ++failures;
      if (first_failure.empty())
        first_failure = "step " + std::to_string(r.frame) + ": " + r.reason;
    }
    const auto& gt = simulator.ground_truth()[r.frame];
    ate2 += (r.ego_pose.translation() - gt.T_world_body.translation())
                .head<2>()
                .squaredNorm();
    ++n;
    if (FLAGS_verbose) {
      std::printf(
          "k %3lld ok %d x (%.2f %.2f %.2f) v %.2f %.2f a %.2f %.2f "
          "iter %d rej %d solve %.1f ms preds %zu %s\n",
          static_cast<long long>(r.frame),
          r.ok,
          r.ego_planar[0],
          r.ego_planar[1],
          r.ego_planar[2],
          r.velocity[0],
          r.velocity[1],
          r.acceleration[0],
          r.acceleration[1],
          r.iterations,
          r.rejected_steps,
          1e3 * r.solve_seconds,
          r.predictions.size(),
          r.reason.c_str());
      std::printf(
          "    true (%.2f %.2f %.2f) plan clearance %.3f object gap %.3f%s "
          "local goal (%.2f %.2f)%s\n",
          gt.ego_pose.x,
          gt.ego_pose.y,
          gt.ego_pose.theta,
          r.min_plan_clearance,
          r.object_gap.gap,
          r.reverse_escape         ? " (retry, reverse escape)"
          : r.reverse_escape_tried ? " (retry, reverse escape failed)"
          : r.dynamic_retry        ? " (retry)"
                                   : "",
          r.local_goal[0],
          r.local_goal[1],
          r.goal_is_final ? " final" : "");
      for (const SolveReport& st : r.stages)
        std::printf("    stage: %s; %s\n",
                    st.BriefReport().c_str(),
                    st.message.c_str());
      for (const ObjectPrediction& p : r.predictions) {
        const auto& gto = gt.objects;
        double true_x = 0, true_y = 0;
        for (const auto& o : gto)
          if (o.object_id == p.object) {
            true_x = o.pose.x;
            true_y = o.pose.y;
          }
        for (const ObjectEstimate& e : r.objects)
          if (e.object == p.object)
            std::printf("    estimate L_%lld (%.2f %.2f %.2f)%s\n",
                        static_cast<long long>(e.frame),
                        e.L.translation().x(),
                        e.L.translation().y(),
                        e.L.translation().z(),
                        e.frame_to_frame ? "" : " (no frame-to-frame)");
        double min_d = 1e9;
        for (size_t i = 0; i < p.poses.size() && i < r.plan_poses.size(); ++i)
          min_d = std::min(
              min_d,
              (p.poses[i].translation().head<2>() - r.plan_poses[i].head<2>())
                  .norm());
        std::printf(
            "    object %lld (last est %lld): true (%.2f %.2f) "
            "pred+1 (%.2f %.2f) pred+N (%.2f %.2f) min |plan-pred| "
            "%.2f (d_ros %.2f)\n",
            static_cast<long long>(p.object),
            static_cast<long long>(p.last_estimate_frame),
            true_x,
            true_y,
            p.poses.front().translation().x(),
            p.poses.front().translation().y(),
            p.poses.back().translation().x(),
            p.poses.back().translation().y(),
            min_d,
            p.d_ros);
      }
    }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  auto maximum = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  };
  const sim::EpisodeSummary& s = simulator.summary();
  std::printf(
      "%s [%s]: %s after %d steps, path %.2f m, min object clearance %.3f m "
      "(centre distance %.3f m), min static clearance %.3f m\n",
      scenario.name.c_str(),
      FLAGS_flow.c_str(),
      sim::ToString(s.status).c_str(),
      s.steps,
      s.path_length,
      s.min_object_clearance,
      s.min_object_clearance + scenario.config.ego.radius +
          (scenario.config.objects.empty() ? 0.0
                                           : scenario.config.objects[0].radius),
      s.min_static_clearance);
  std::printf("  ego ATE %.3f m; %d failed steps%s%s\n",
              n ? std::sqrt(ate2 / n) : 0.0,
              failures,
              first_failure.empty() ? "" : ", first: ",
              first_failure.c_str());
  std::printf(
      "  solve per step: median %.1f ms, max %.1f ms; whole step: median %.1f "
      "ms, max %.1f ms; %.1f iterations (%.2f rejected) per step\n",
      median(solve_ms),
      maximum(solve_ms),
      median(step_ms),
      maximum(step_ms),
      n ? double(iterations) / n : 0.0,
      n ? double(rejected) / n : 0.0);
  return 0;
}
