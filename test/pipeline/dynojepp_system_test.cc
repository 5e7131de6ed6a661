#include "dynojepp/pipeline/dynojepp_system.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dynojepp/eval/metrics.h"
#include "dynojepp/eval/run_record.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/pipeline/sim_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

constexpr int kSteps = 100;

std::string ScenarioPath(const std::string& name) {
  return std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/" + name + ".yaml";
}

// Tight tolerances everywhere: the equalities below compare converged
// solves (DESIGN.md §2: Ceres' defaults stop up to 9e-5 short).
void Tighten(ceres::Solver::Options* o) {
  o->function_tolerance = 1e-15;
  o->gradient_tolerance = 1e-14;
  o->parameter_tolerance = 1e-13;
  o->max_num_iterations = 100;
}

DynoJeppConfig TestConfig(const sim::SimulatorConfig& sim_config,
                          double resolution,
                          FlowConfig flow) {
  DynoJeppConfig c = SimDynoJeppConfig(sim_config, resolution, flow);
  Tighten(&c.solver);
  Tighten(&c.estimator.solver);
  // Converged solves, so without the estimation stage's absolute criterion
  // too (RemainingDecreaseEndsOnlyTheEstimationStage tests it).
  c.estimation_stage.remaining_decrease_tolerance = 0.0;
  // Nor with its CG cap: at these tolerances a capped stage (inexact steps)
  // can run into the iteration limit (step 50 of the exp03 run: 101
  // iterations, ego 3e-6 from the converged estimate);
  // LinearSolverCapBoundsTheEstimationStage tests it.
  c.estimation_stage.max_linear_solver_iterations = 0;
  c.max_rounds = 5;
  // A shorter window keeps the test's cost down (five runs of 100 steps).
  c.estimator.window_size = 10;
  return c;
}

// One closed-loop `directed` run of exp03 (head-on in an aisle), recorded.
struct Recording {
  sim::Scenario scenario;
  OccupancyGrid map;
  std::unique_ptr<Esdf> esdf;
  std::vector<sim::Frame> frames;
  std::vector<StepResult> results;
  std::vector<sim::GroundTruthFrame> ground_truth;
  std::map<int64_t, double> radii;
};

const Recording& DirectedRun() {
  static Recording* rec = [] {
    auto* r = new Recording;
    r->scenario = sim::LoadScenario(ScenarioPath("exp03_head_on"), &r->map);
    // Fewer landmarks than the scenario's (cost of the test only).
    r->scenario.config.landmarks.spacing = 1.0;
    r->scenario.config.landmarks.heights = {0.5, 1.3};
    r->esdf = std::make_unique<Esdf>(r->map);
    sim::Simulator simulator(r->scenario.config, r->map);
    DynoJeppController controller(
        TestConfig(
            r->scenario.config, r->map.resolution, FlowConfig::kDirected),
        r->scenario.config,
        r->esdf.get());
    for (const auto& o : r->scenario.config.objects) r->radii[o.id] = o.radius;
    while (simulator.status() == sim::EpisodeStatus::kRunning &&
           static_cast<int>(r->frames.size()) < kSteps) {
      r->frames.push_back(simulator.frame());
      simulator.Step(controller.Compute(simulator.frame()));
    }
    r->results = controller.results();
    r->ground_truth = simulator.ground_truth();
    return r;
  }();
  return *rec;
}

// The same measurements through another config (open loop: its commands are
// not executed).
// A system for the recording's scenario (TestConfig, then `tweak`), its goal
// set.
std::unique_ptr<DynoJeppSystem> SystemFor(
    const Recording& rec,
    FlowConfig flow,
    bool evaluate_true_costs,
    const std::function<void(DynoJeppConfig*)>& tweak) {
  DynoJeppConfig config =
      TestConfig(rec.scenario.config, rec.map.resolution, flow);
  config.evaluate_true_costs = evaluate_true_costs;
  if (tweak) tweak(&config);
  auto system = std::make_unique<DynoJeppSystem>(config, rec.esdf.get());
  const auto& c = rec.scenario.config;
  EXPECT_TRUE(system
                  ->SetGoal(Eigen::Vector2d(c.ego_start.x, c.ego_start.y),
                            Eigen::Vector3d(c.ego_goal.x, c.ego_goal.y, 0.0))
                  .ok());
  return system;
}

// The recording's frame k as the system's input.
StepInput InputOf(const Recording& rec, size_t k) {
  StepInput in = StepInputFromSim(rec.frames[k]);
  in.object_radii = rec.radii;
  return in;
}

std::vector<StepResult> Replay(
    const Recording& rec,
    FlowConfig flow,
    bool evaluate_true_costs = false,
    const std::function<void(DynoJeppConfig*)>& tweak = nullptr,
    size_t max_frames = std::numeric_limits<size_t>::max()) {
  const std::unique_ptr<DynoJeppSystem> system =
      SystemFor(rec, flow, evaluate_true_costs, tweak);
  std::vector<StepResult> out;
  for (size_t k = 0; k < rec.frames.size() && k < max_frames; ++k)
    out.push_back(system->Step(InputOf(rec, k)));
  return out;
}

// Replay (directed, open loop, `frames` frames) with the library's default
// solver and estimation stage (TestConfig converges every stage, where any
// two solvers agree), then `tweak`; lm_diagonal > 0 damps with that
// constant diagonal instead of diag(J^T J) (a solver that differs).
std::vector<StepResult> ReplayDefaultSolver(
    const Recording& rec,
    size_t frames,
    double lm_diagonal,
    const std::function<void(DynoJeppConfig*)>& tweak) {
  return Replay(
      rec,
      FlowConfig::kDirected,
      false,
      [&](DynoJeppConfig* c) {
        const DynoJeppConfig defaults;
        c->solver = defaults.solver;
        c->estimation_stage = defaults.estimation_stage;
        tweak(c);
        if (lm_diagonal > 0.0) {
          c->solver.min_lm_diagonal = lm_diagonal;
          c->solver.max_lm_diagonal = lm_diagonal;
        }
      },
      frames);
}

// Estimation alone on the same measurements: X_k and the object poses right
// after frame k.
struct Reference {
  std::vector<SE3d> poses;
  std::vector<std::map<int64_t, SE3d>> objects;
};

const Reference& EstimationOnly() {
  static Reference* ref = [] {
    const Recording& rec = DirectedRun();
    auto* r = new Reference;
    const DynoJeppConfig c = TestConfig(
        rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
    Estimator estimator(c.estimator);
    for (const sim::Frame& f : rec.frames) {
      const Status s = estimator.AddFrame(StepInputFromSim(f).frame);
      EXPECT_TRUE(s.ok()) << s.message();
      r->poses.push_back(estimator.Pose(f.k).value());
      std::map<int64_t, SE3d> objects;
      for (int64_t o : estimator.Objects()) {
        const Result<SE3d> L = estimator.ObjectPose(o, f.k);
        if (L.ok()) objects[o] = L.value();
      }
      r->objects.push_back(objects);
    }
    return r;
  }();
  return *ref;
}

double PoseDistance(const SE3d& a, const SE3d& b) {
  return std::max((a.translation() - b.translation()).norm(),
                  a.rotation().angularDistance(b.rotation()));
}

// Largest difference between two runs' per-step estimates (ego and in-view
// objects) over their first `frames` steps; the same objects in view.
double MaxRunDifference(const std::vector<StepResult>& a,
                        const std::vector<StepResult>& b,
                        size_t frames) {
  double worst = 0.0;
  for (size_t k = 0; k < frames; ++k) {
    worst = std::max(worst, PoseDistance(a[k].ego_pose, b[k].ego_pose));
    EXPECT_EQ(a[k].objects.size(), b[k].objects.size()) << k;
    for (size_t j = 0; j < a[k].objects.size() && j < b[k].objects.size();
         ++j) {
      worst =
          std::max(worst, PoseDistance(a[k].objects[j].L, b[k].objects[j].L));
    }
  }
  return worst;
}

// A run's mean ego position error against the recording's ground truth over
// its first `frames` steps.
double MeanPositionError(const Recording& rec,
                         const std::vector<StepResult>& run,
                         size_t frames) {
  double sum = 0.0;
  for (size_t k = 0; k < frames; ++k) {
    sum += (run[k].ego_pose.translation() -
            rec.ground_truth[k].T_world_body.translation())
               .norm();
  }
  return sum / static_cast<double>(frames);
}

// Largest difference between a run's per-step estimates (ego and in-view
// objects) and the estimation-only reference, over the steps before `end`.
double MaxEstimateDifference(const std::vector<StepResult>& results,
                             size_t end = 1000000) {
  const Reference& ref = EstimationOnly();
  double worst = 0.0;
  size_t worst_k = 0;
  EXPECT_EQ(results.size(), ref.poses.size());
  for (size_t k = 0; k < results.size() && k < ref.poses.size() && k < end;
       ++k) {
    const double before = worst;
    worst = std::max(worst, PoseDistance(results[k].ego_pose, ref.poses[k]));
    for (const ObjectEstimate& o : results[k].objects) {
      if (!o.in_view) continue;
      auto it = ref.objects[k].find(o.object);
      EXPECT_NE(it, ref.objects[k].end());
      if (it != ref.objects[k].end())
        worst = std::max(worst, PoseDistance(o.L, it->second));
    }
    if (worst > before) worst_k = k;
  }
  // The first step that differs by more than 1e-6, with its solve.
  for (size_t k = 0; k < results.size() && k < ref.poses.size(); ++k) {
    if (PoseDistance(results[k].ego_pose, ref.poses[k]) > 1e-6 ||
        k == worst_k) {
      std::cout << "  step " << k << ": ego differs by "
                << PoseDistance(results[k].ego_pose, ref.poses[k]) << "; "
                << results[k].solve.BriefReport() << "\n";
      break;
    }
  }
  return worst;
}

TEST(DynoJeppSystemTest, ClosedLoopDirectedRunIsHealthy) {
  const Recording& rec = DirectedRun();
  ASSERT_EQ(rec.results.size(), static_cast<size_t>(kSteps));
  int ok = 0, with_prediction = 0;
  for (const StepResult& r : rec.results) {
    ok += r.ok;
    with_prediction += !r.predictions.empty();
    EXPECT_TRUE(r.ok) << "step " << r.frame << ": " << r.reason;
  }
  EXPECT_EQ(ok, kSteps);
  // Every step whose frame and previous frame measured the object predicts
  // it (it enters the 10 m depth range at about k = 43).
  int expected = 0;
  for (size_t k = 1; k < rec.frames.size(); ++k) {
    expected += !rec.frames[k].object_points.empty() &&
                !rec.frames[k - 1].object_points.empty();
  }
  EXPECT_GE(with_prediction, expected - 2);
  EXPECT_GT(expected, 30);
  // The robot made progress towards the goal (east).
  EXPECT_GT(rec.ground_truth.back().ego_pose.x,
            rec.scenario.config.ego_start.x + 3.0);
}

size_t FirstStepWithPrediction(const std::vector<StepResult>& results) {
  for (size_t k = 0; k < results.size(); ++k)
    if (!results[k].predictions.empty()) return k;
  return results.size();
}

// Estimation + planning in one directed solve: the estimate equals the
// estimation-only one.
TEST(DynoJeppSystemTest, DirectedEstimatesEqualEstimationOnlyWithoutObjects) {
  const std::vector<StepResult>& results = DirectedRun().results;
  const size_t first = FirstStepWithPrediction(results);
  ASSERT_GT(first, 30u);
  const double diff = MaxEstimateDifference(results, first);
  std::cout << "directed vs estimation-only before the first prediction (step "
            << first << "): max difference " << diff << "\n";
  EXPECT_LT(diff, 1e-6);
}

// The acceptance test of DynoJEPP (issue #5): over the whole closed loop,
// with predictions and dynamic obstacle factors in the problem, `directed`
// estimates equal estimation alone (both converged tightly). The default
// kModuleSweep meets it; the single joint LM solve (kJointLM) does not
// (README "The joint step": 0.28 over the run).
TEST(DynoJeppSystemTest, DirectedEstimatesEqualEstimationOnly) {
  const double diff = MaxEstimateDifference(DirectedRun().results);
  std::cout << "directed vs estimation-only: max difference " << diff << "\n";
  EXPECT_LT(diff, 1e-6);
}

// Every stage of the directed module sweep takes its initial and final cost
// from Ceres' summary (no Problem::Evaluate; the estimation and prediction
// stages move the sources of downstream directed factors, whose residual
// blocks are re-evaluated to correct the final cost), and they are the true
// costs: the same replay with both costs re-evaluated (the behaviour before
// issue #8) solves identically and reports the same costs to round-off.
TEST(DynoJeppSystemTest, StageCostsFromCeresAreTheTrueCosts) {
  const Recording& rec = DirectedRun();
  const std::vector<StepResult>& fast = rec.results;
  const std::vector<StepResult> evaluated =
      Replay(rec, FlowConfig::kDirected, /*evaluate_true_costs=*/true);
  ASSERT_EQ(fast.size(), evaluated.size());
  int stages = 0, corrected = 0;
  for (size_t k = 0; k < fast.size(); ++k) {
    ASSERT_EQ(fast[k].stages.size(), evaluated[k].stages.size()) << k;
    for (size_t s = 0; s < fast[k].stages.size(); ++s) {
      const SolveReport& a = fast[k].stages[s];
      const SolveReport& b = evaluated[k].stages[s];
      EXPECT_EQ(a.true_cost_evaluations, 0) << k << " " << s;
      EXPECT_EQ(b.true_cost_evaluations, 2) << k << " " << s;
      EXPECT_EQ(b.reevaluated_residual_blocks, 0) << k << " " << s;
      corrected += a.reevaluated_residual_blocks > 0;
      EXPECT_EQ(a.iterations, b.iterations) << k << " " << s;
      EXPECT_NEAR(a.initial_cost, b.initial_cost, 1e-11 * (1 + b.initial_cost))
          << k << " " << s;
      EXPECT_NEAR(a.final_cost, b.final_cost, 1e-11 * (1 + b.final_cost))
          << k << " " << s;
      ++stages;
    }
  }
  EXPECT_GT(stages, 2 * static_cast<int>(fast.size()));
  EXPECT_GT(corrected, 0);
}

// DynoJeppConfig::StageOptions::initial_trust_region_radius reaches the
// planning stage only. Open loop on the recorded frames: the radius given
// explicitly at Ceres' default changes nothing against 0 (= the solver's,
// bit for bit); a tiny one
// costs the planning stages many more LM iterations and leaves the
// estimation and prediction stages' iterations and the estimates alone (not
// bit for bit: the directed planning factors on X_k are in the estimation
// stage's reduced program, their constant cost depends on the warm start,
// i.e. on the previous plan, and enters Ceres' relative function tolerance).
TEST(DynoJeppSystemTest, PlanningTrustRegionRadiusIsPerStage) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 40;
  const auto with_radius = [&](double radius) {
    return Replay(
        rec,
        FlowConfig::kDirected,
        false,
        [radius](DynoJeppConfig* c) {
          c->planning_stage.initial_trust_region_radius = radius;
        },
        kFrames);
  };
  const std::vector<StepResult> base = with_radius(0.0);  // the solver's
  const std::vector<StepResult> same =
      with_radius(ceres::Solver::Options().initial_trust_region_radius);
  const std::vector<StepResult> tiny = with_radius(1e-3);
  ASSERT_EQ(base.size(), kFrames);
  ASSERT_EQ(same.size(), kFrames);
  ASSERT_EQ(tiny.size(), kFrames);
  int base_planning = 0, tiny_planning = 0, base_upstream = 0,
      tiny_upstream = 0;
  double max_pose_difference = 0.0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(base[k].ok) << k << ": " << base[k].reason;
    ASSERT_EQ(same[k].stages.size(), base[k].stages.size()) << k;
    for (size_t s = 0; s < base[k].stages.size(); ++s) {
      EXPECT_EQ(same[k].stages[s].iterations, base[k].stages[s].iterations);
      EXPECT_EQ(same[k].stages[s].final_cost, base[k].stages[s].final_cost)
          << k << " " << s;
    }
    EXPECT_EQ(same[k].plan_poses, base[k].plan_poses) << k;
    // The planning stage is the last unless the plan check re-solved it.
    ASSERT_GE(tiny[k].stages.size(), 2u) << k;
    ASSERT_FALSE(base[k].dynamic_retry || tiny[k].dynamic_retry) << k;
    ASSERT_EQ(tiny[k].stages.size(), base[k].stages.size()) << k;
    const size_t planning = base[k].stages.size() - 1;
    for (size_t s = 0; s < planning; ++s) {
      base_upstream += base[k].stages[s].iterations;
      tiny_upstream += tiny[k].stages[s].iterations;
    }
    max_pose_difference = std::max(
        max_pose_difference, PoseDistance(tiny[k].ego_pose, base[k].ego_pose));
    base_planning += base[k].stages[planning].iterations;
    tiny_planning += tiny[k].stages[planning].iterations;
  }
  std::cout << "planning iterations " << base_planning << " -> "
            << tiny_planning << ", upstream " << base_upstream << " -> "
            << tiny_upstream << ", max pose difference " << max_pose_difference
            << "\n";
  EXPECT_LT(max_pose_difference, 1e-6);
  // Measured +3 % to +12 % (the coupling above moves Ceres' termination by
  // an iteration here and there); the tiny radius in the estimation stage
  // too: +74 %.
  EXPECT_LT(tiny_upstream, base_upstream + base_upstream * 3 / 10);
  // From 1e-3 the radius needs ~15 successful steps to reach the default's.
  EXPECT_GT(tiny_planning, base_planning + 5 * static_cast<int>(kFrames));
}

// DynoJeppConfig::StageOptions::remaining_decrease_tolerance (the
// estimation stage's default) ends estimation stages early and only them,
// and the estimates are as close to the truth as those of the stage solved
// to tight tolerances (TestConfig). Open loop on the recorded frames.
TEST(DynoJeppSystemTest, RemainingDecreaseEndsOnlyTheEstimationStage) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 40;
  const double tolerance =
      DynoJeppConfig().estimation_stage.remaining_decrease_tolerance;
  ASSERT_GT(tolerance, 0.0);
  const std::vector<StepResult> base = Replay(
      rec,
      FlowConfig::kDirected,
      false,
      [tolerance](DynoJeppConfig* c) {
        c->estimation_stage.remaining_decrease_tolerance = tolerance;
      },
      kFrames);
  const std::vector<StepResult> off =
      Replay(rec, FlowConfig::kDirected, false, nullptr, kFrames);
  ASSERT_EQ(base.size(), kFrames);
  ASSERT_EQ(off.size(), kFrames);
  int ended = 0, base_iterations = 0, off_iterations = 0;
  double max_pose_difference = 0.0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(base[k].ok) << k << ": " << base[k].reason;
    ASSERT_TRUE(off[k].ok) << k << ": " << off[k].reason;
    ASSERT_FALSE(base[k].stages.empty());
    ASSERT_FALSE(off[k].stages.empty());
    ended += base[k].stages[0].termination == ceres::USER_SUCCESS;
    EXPECT_NE(off[k].stages[0].termination, ceres::USER_SUCCESS) << k;
    for (const std::vector<StepResult>* run : {&base, &off}) {
      for (size_t s = 1; s < (*run)[k].stages.size(); ++s)
        EXPECT_NE((*run)[k].stages[s].termination, ceres::USER_SUCCESS)
            << k << " " << s;
    }
    base_iterations += base[k].stages[0].iterations;
    off_iterations += off[k].stages[0].iterations;
    max_pose_difference = std::max(
        max_pose_difference, PoseDistance(base[k].ego_pose, off[k].ego_pose));
  }
  const double base_error = MeanPositionError(rec, base, kFrames);
  const double off_error = MeanPositionError(rec, off, kFrames);
  std::cout << "mean position error " << off_error << " -> " << base_error
            << "\n";
  std::cout << "estimation stages ended early " << ended << "/" << kFrames
            << ", estimation iterations " << off_iterations << " -> "
            << base_iterations << ", max pose difference "
            << max_pose_difference << "\n";
  EXPECT_GT(ended, static_cast<int>(kFrames) / 4);
  EXPECT_LT(base_iterations, off_iterations);
  // Measured: 626 -> 125 iterations, 6.48 -> 6.47 mm mean error, the two
  // at most 1.4 mm apart (the steps of the window's marginalisation differ a
  // little; not a drift: 0.05 mm again at frame 38).
  EXPECT_LT(base_error, 1.02 * off_error);
  EXPECT_LT(max_pose_difference, 2e-3);

  DynoJeppConfig bad = TestConfig(
      rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
  for (double t :
       {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    bad.planning_stage.remaining_decrease_tolerance = t;
    EXPECT_THROW(DynoJeppSystem(bad, rec.esdf.get()), std::invalid_argument)
        << t;
  }
}

// DynoJeppConfig::StageOptions::max_linear_solver_iterations caps the CG
// iterations of every LM iteration of its stage, and the estimates stay
// those of the uncapped stage (inexact steps, the same optimum at the
// tests' tight tolerances). Open loop on the recorded frames.
TEST(DynoJeppSystemTest, LinearSolverCapBoundsTheEstimationStage) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 40;
  constexpr int kCap = 2;
  const auto with_cap = [&](int cap) {
    return Replay(
        rec,
        FlowConfig::kDirected,
        false,
        [cap](DynoJeppConfig* c) {
          c->estimation_stage.max_linear_solver_iterations = cap;
        },
        kFrames);
  };
  const std::vector<StepResult> capped = with_cap(kCap);
  const std::vector<StepResult> free = with_cap(0);  // the solver's 500
  ASSERT_EQ(capped.size(), kFrames);
  ASSERT_EQ(free.size(), kFrames);
  int binding = 0, capped_cg = 0, free_cg = 0;
  double max_pose_difference = 0.0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(capped[k].ok) << k << ": " << capped[k].reason;
    ASSERT_TRUE(free[k].ok) << k << ": " << free[k].reason;
    ASSERT_FALSE(capped[k].stages.empty());
    ASSERT_FALSE(free[k].stages.empty());
    const SolveReport& c = capped[k].stages[0];
    const SolveReport& f = free[k].stages[0];
    EXPECT_LE(c.linear_solver_iterations, kCap * c.iterations) << k;
    binding += f.linear_solver_iterations > kCap * f.iterations;
    capped_cg += c.linear_solver_iterations;
    free_cg += f.linear_solver_iterations;
    max_pose_difference =
        std::max(max_pose_difference,
                 PoseDistance(capped[k].ego_pose, free[k].ego_pose));
  }
  const double capped_error = MeanPositionError(rec, capped, kFrames);
  const double free_error = MeanPositionError(rec, free, kFrames);
  std::cout << "estimation CG iterations " << free_cg << " -> " << capped_cg
            << " (cap binding in " << binding << "/" << kFrames
            << " uncapped stages), max pose difference " << max_pose_difference
            << ", mean position error " << free_error << " -> " << capped_error
            << "\n";
  EXPECT_GT(binding, static_cast<int>(kFrames) / 2);
  // Measured: 5486 -> 6200 CG iterations (more, cruder LM steps), 1.8 mm
  // apart at most (the marginalisations linearise at slightly different
  // points, as in RemainingDecreaseEndsOnlyTheEstimationStage).
  EXPECT_LT(capped_error, 1.05 * free_error);
  EXPECT_LT(max_pose_difference, 5e-3);

  DynoJeppConfig bad = TestConfig(
      rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
  bad.prediction_stage.max_linear_solver_iterations = -1;
  EXPECT_THROW(DynoJeppSystem(bad, rec.esdf.get()), std::invalid_argument);
}

// Ceres' Jacobi scaling is off by default (README "Performance", session
// 10): its LM damping is diag(J^T J) of the Jacobian it solves with, so a
// constant column scaling changes neither the damped steps nor the CG
// iterates (block-diagonal preconditioner), only round-off. Open loop with
// the default (inexact) estimation stage, the runs with and without it take
// the same LM and CG iterations and stay at round-off distance; a solver
// that is not scale-invariant in the same way (Ceres' damping with the
// identity instead of diag(J^T J), i.e. min_lm_diagonal = max_lm_diagonal =
// 1) lands measurably elsewhere.
TEST(DynoJeppSystemTest, JacobiScalingOffIsTheSameSolver) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 60;
  EXPECT_FALSE(DynoJeppConfig().solver.jacobi_scaling);
  const auto run = [&](bool scaling, double lm_diagonal) {
    return ReplayDefaultSolver(
        rec, kFrames, lm_diagonal, [=](DynoJeppConfig* c) {
          c->solver.jacobi_scaling = scaling;
          // Ceres' own scaling is what is tested.
          c->native_estimation = false;
        });
  };
  const std::vector<StepResult> off = run(false, 0.0);
  const std::vector<StepResult> on = run(true, 0.0);
  const std::vector<StepResult> identity_damping = run(false, 1.0);
  ASSERT_EQ(off.size(), kFrames);
  ASSERT_EQ(on.size(), kFrames);
  ASSERT_EQ(identity_damping.size(), kFrames);
  int same_iterations = 0, same_cg = 0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_FALSE(off[k].stages.empty()) << k << ": " << off[k].reason;
    ASSERT_FALSE(on[k].stages.empty()) << k << ": " << on[k].reason;
    same_iterations +=
        off[k].stages[0].iterations == on[k].stages[0].iterations;
    same_cg += off[k].stages[0].linear_solver_iterations ==
               on[k].stages[0].linear_solver_iterations;
  }
  const double equivalent = MaxRunDifference(off, on, kFrames);
  const double different = MaxRunDifference(off, identity_damping, kFrames);
  std::cout << "estimation stages with the same LM / CG iteration counts: "
            << same_iterations << " / " << same_cg << " of " << kFrames
            << "; largest pose difference " << equivalent
            << " (identity damping: " << different << ")\n";
  // Measured: the same LM and CG counts in all 60 stages, poses 0.9e-9
  // apart (2.5e-9 in session 10: the distance moves with round-off
  // elsewhere, e.g. the marginaliser's); identity damping 9.3e-3.
  EXPECT_EQ(same_iterations, static_cast<int>(kFrames));
  EXPECT_GE(same_cg, static_cast<int>(kFrames) - 2);
  EXPECT_LT(equivalent, 1e-7);
  EXPECT_GT(different, 100.0 * equivalent);
}

// DynoJeppConfig::native_estimation (graph/schur_lm.h): the estimation stage
// minimised by SchurLmSolve instead of ceres::Solve is the same solve up to
// round-off. Open loop on the recorded frames with the default (inexact)
// estimation stage: the same LM iteration counts, CG counts within one of
// Ceres', and estimates as close as two runs of Ceres that differ only in
// round-off (Jacobi scaling on / off, JacobiScalingOffIsTheSameSolver); a
// solver that differs (identity damping) lands orders of magnitude further.
TEST(DynoJeppSystemTest, NativeEstimationSolvesAsCeres) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 60;
  EXPECT_TRUE(DynoJeppConfig().native_estimation);
  const auto run = [&](bool native, double lm_diagonal) {
    return ReplayDefaultSolver(
        rec, kFrames, lm_diagonal, [=](DynoJeppConfig* c) {
          c->native_estimation = native;
          // Ceres' JACOBI (the default; ChainPreconditionerSolvesAsJacobi:
          // the chains').
          c->chain_preconditioner = false;
        });
  };
  const std::vector<StepResult> ceres_run = run(false, 0.0);
  const std::vector<StepResult> native = run(true, 0.0);
  const std::vector<StepResult> identity_damping = run(false, 1.0);
  ASSERT_EQ(ceres_run.size(), kFrames);
  ASSERT_EQ(native.size(), kFrames);
  ASSERT_EQ(identity_damping.size(), kFrames);
  int same_iterations = 0, close_cg = 0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(native[k].ok) << k << ": " << native[k].reason;
    ASSERT_FALSE(native[k].stages.empty()) << k;
    ASSERT_FALSE(ceres_run[k].stages.empty()) << k;
    const SolveReport& a = native[k].stages[0];
    const SolveReport& b = ceres_run[k].stages[0];
    EXPECT_TRUE(a.usable()) << k << ": " << a.message;
    same_iterations += a.iterations == b.iterations;
    close_cg +=
        std::abs(a.linear_solver_iterations - b.linear_solver_iterations) <= 1;
    // (Round-off of earlier frames' estimates: measured up to 4.5e-9.)
    EXPECT_NEAR(a.initial_cost, b.initial_cost, 1e-7 * b.initial_cost) << k;
    EXPECT_NEAR(a.final_cost, b.final_cost, 1e-7 * b.final_cost) << k;
  }
  const double equivalent = MaxRunDifference(ceres_run, native, kFrames);
  const double different =
      MaxRunDifference(ceres_run, identity_damping, kFrames);
  std::cout << "estimation stages with the same LM iteration count: "
            << same_iterations << ", CG within one: " << close_cg << " of "
            << kFrames << "; largest pose difference " << equivalent
            << " (identity damping: " << different << ")\n";
  // Measured: the same LM counts and CG counts within one in all 60
  // stages, poses 1.4e-9 apart (3.8e-9 before the fused Schur product of
  // session 13); identity damping 9.3e-3.
  EXPECT_EQ(same_iterations, static_cast<int>(kFrames));
  EXPECT_GE(close_cg, static_cast<int>(kFrames) - 2);
  EXPECT_LT(equivalent, 1e-7);
  EXPECT_GT(different, 100.0 * equivalent);
}

// DynoJeppConfig::chain_preconditioner (SchurLmSolve): the native
// estimation stage's CG with each object's motions preconditioned together
// takes fewer CG iterations than with JACOBI and lands as close to the
// truth. Open loop on the recorded frames with the default (inexact)
// estimation stage; the two runs differ by CG's tolerance, not round-off.
TEST(DynoJeppSystemTest, ChainPreconditionerSolvesAsJacobi) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 60;
  EXPECT_FALSE(DynoJeppConfig().chain_preconditioner);
  const auto run = [&](bool chains) {
    return ReplayDefaultSolver(rec, kFrames, 0.0, [=](DynoJeppConfig* c) {
      c->chain_preconditioner = chains;
    });
  };
  const std::vector<StepResult> jacobi = run(false);
  const std::vector<StepResult> chained = run(true);
  ASSERT_EQ(jacobi.size(), kFrames);
  ASSERT_EQ(chained.size(), kFrames);
  int cg_jacobi = 0, cg_chained = 0, lm_jacobi = 0, lm_chained = 0;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(chained[k].ok) << k << ": " << chained[k].reason;
    ASSERT_TRUE(jacobi[k].ok) << k << ": " << jacobi[k].reason;
    ASSERT_FALSE(chained[k].stages.empty()) << k;
    ASSERT_FALSE(jacobi[k].stages.empty()) << k;
    cg_jacobi += jacobi[k].stages[0].linear_solver_iterations;
    cg_chained += chained[k].stages[0].linear_solver_iterations;
    lm_jacobi += jacobi[k].stages[0].iterations;
    lm_chained += chained[k].stages[0].iterations;
  }
  const double error_jacobi = MeanPositionError(rec, jacobi, kFrames);
  const double error_chained = MeanPositionError(rec, chained, kFrames);
  const double apart = MaxRunDifference(jacobi, chained, kFrames);
  std::cout << "estimation CG iterations " << cg_jacobi << " -> " << cg_chained
            << ", LM iterations " << lm_jacobi << " -> " << lm_chained
            << ", mean position error " << error_jacobi << " -> "
            << error_chained << ", largest pose difference " << apart << "\n";
  // Measured: 1010 -> 918 CG iterations (this recording has one object at
  // a time; the reference scene's three objects: 14 -> 7 per frame), 185 ->
  // 184 LM iterations, the mean position error 6.4748 -> 6.4731 mm, 5.0 mm
  // apart at most (an object's pose; the marginalisations linearise at
  // slightly different points, as in the CG cap test above).
  EXPECT_LT(cg_chained, 0.95 * cg_jacobi);
  EXPECT_LE(lm_chained, lm_jacobi + static_cast<int>(kFrames) / 20);
  EXPECT_LT(error_chained, 1.05 * error_jacobi);
  EXPECT_LT(apart, 1e-2);
}

// The pose's 7 parameters, for bit-for-bit comparisons.
std::vector<double> Params(const SE3d& X) {
  std::vector<double> p(kPoseSize);
  X.ToArray(p.data());
  return p;
}

// defer_marginalization moves the marginalisation after the command, to
// FinishPendingWork or the start of the next Step, and changes nothing else:
// every step's command, plan, estimates and iterations are those of the
// marginalisation at the end of the Step, bit for bit (the library's default
// solver; the window of 10 frames is full from frame 10 on).
TEST(DynoJeppSystemTest, DeferredMarginalizationStepsAsImmediate) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 40;
  EXPECT_FALSE(DynoJeppConfig().defer_marginalization);
  const auto defaults = [](DynoJeppConfig* c) {
    const DynoJeppConfig d;
    c->solver = d.solver;
    c->estimation_stage = d.estimation_stage;
  };
  const std::vector<StepResult> immediate =
      Replay(rec, FlowConfig::kDirected, false, defaults, kFrames);
  ASSERT_EQ(immediate.size(), kFrames);

  const std::unique_ptr<DynoJeppSystem> deferred =
      SystemFor(rec, FlowConfig::kDirected, false, [&](DynoJeppConfig* c) {
        defaults(c);
        c->defer_marginalization = true;
      });
  DynoJeppSystem& system = *deferred;
  int by_step = 0, by_call = 0, immediate_count = 0;
  for (size_t k = 0; k < kFrames; ++k) {
    const StepResult d = system.Step(InputOf(rec, k));
    const StepResult& i = immediate[k];
    ASSERT_TRUE(i.ok) << k << ": " << i.reason;
    ASSERT_TRUE(d.ok) << k << ": " << d.reason;
    EXPECT_EQ(Params(d.ego_pose), Params(i.ego_pose)) << k;
    EXPECT_EQ(d.acceleration, i.acceleration) << k;
    EXPECT_EQ(d.velocity, i.velocity) << k;
    EXPECT_EQ(d.plan_poses, i.plan_poses) << k;
    EXPECT_EQ(d.iterations, i.iterations) << k;
    EXPECT_EQ(d.solve.final_cost, i.solve.final_cost) << k;
    ASSERT_EQ(d.objects.size(), i.objects.size()) << k;
    for (size_t j = 0; j < d.objects.size(); ++j) {
      EXPECT_EQ(Params(d.objects[j].L), Params(i.objects[j].L)) << k;
      EXPECT_EQ(Params(d.objects[j].H), Params(i.objects[j].H)) << k;
    }
    ASSERT_EQ(d.predictions.size(), i.predictions.size()) << k;
    for (size_t j = 0; j < d.predictions.size(); ++j) {
      ASSERT_EQ(d.predictions[j].poses.size(), i.predictions[j].poses.size());
      for (size_t t = 0; t < d.predictions[j].poses.size(); ++t) {
        EXPECT_EQ(Params(d.predictions[j].poses[t]),
                  Params(i.predictions[j].poses[t]))
            << k;
      }
    }
    immediate_count += i.estimation.marginalized;
    by_step += d.estimation.marginalized;  // the one the last Step left
    // The command is out before this frame's marginalisation.
    EXPECT_EQ(system.estimator().MarginalizationPending(), k >= 10) << k;
    // Every other frame the caller runs it; otherwise the next Step does.
    if (k % 2 == 0) {
      FrameSummary pending;
      ASSERT_TRUE(system.FinishPendingWork(&pending).ok()) << k;
      EXPECT_EQ(pending.marginalized, k >= 10) << k;
      by_call += pending.marginalized;
      EXPECT_FALSE(system.estimator().MarginalizationPending()) << k;
      FrameSummary again;  // nothing left: a no-op
      ASSERT_TRUE(system.FinishPendingWork(&again).ok()) << k;
      EXPECT_FALSE(again.marginalized) << k;
    }
  }
  EXPECT_EQ(immediate_count, static_cast<int>(kFrames) - 10);
  // The frames 11, 13, ... are marginalised by the next Step, the others by
  // FinishPendingWork; frame 39's is still pending.
  EXPECT_EQ(by_step, 14);
  EXPECT_EQ(by_call, 15);
}

// native_estimation with estimation-stage options SchurLm does not
// implement (here SPARSE_SCHUR) is Ceres' solve, bit for bit: the stage's
// held blocks are frozen for Ceres as without the option.
TEST(DynoJeppSystemTest, NativeEstimationFallsBackToCeres) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 25;
  const auto run = [&](bool native) {
    return Replay(
        rec,
        FlowConfig::kDirected,
        false,
        [=](DynoJeppConfig* c) {
          c->native_estimation = native;
          c->estimation_stage.linear_solver = ceres::SPARSE_SCHUR;
        },
        kFrames);
  };
  const std::vector<StepResult> with = run(true);
  const std::vector<StepResult> without = run(false);
  ASSERT_EQ(with.size(), kFrames);
  ASSERT_EQ(without.size(), kFrames);
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_FALSE(with[k].stages.empty()) << k << ": " << with[k].reason;
    EXPECT_EQ(with[k].stages[0].iterations, without[k].stages[0].iterations)
        << k;
    EXPECT_EQ(with[k].stages[0].linear_solver_iterations,
              without[k].stages[0].linear_solver_iterations)
        << k;
  }
  EXPECT_EQ(MaxRunDifference(with, without, kFrames), 0.0);
}

// DynoJeppConfig::downstream_subproblems (Window::SubProblem): the stages
// without the estimation blocks solved on their own factors solve exactly as
// on the whole window with the rest held. Open loop on the recorded frames
// for the three staged configs: bit for bit the same estimates, predictions
// and plans, the same iterations per stage, and per downstream stage the
// same cost decrease (its costs are now those of its own factors: the held
// factors' constant is not in them).
TEST(DynoJeppSystemTest, DownstreamSubproblemsSolveTheSame) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 60;
  EXPECT_TRUE(DynoJeppConfig().downstream_subproblems);
  for (FlowConfig flow : {FlowConfig::kDirected,
                          FlowConfig::kDecoupled,
                          FlowConfig::kCooperative}) {
    const auto run = [&](bool sub) {
      return Replay(
          rec,
          flow,
          false,
          [=](DynoJeppConfig* c) {
            c->downstream_subproblems = sub;
            // Ceres on both sides: the sub-problem is what is tested.
            c->native_downstream = false;
          },
          kFrames);
    };
    const std::vector<StepResult> own = run(true);
    const std::vector<StepResult> held = run(false);
    ASSERT_EQ(own.size(), kFrames);
    ASSERT_EQ(held.size(), kFrames);
    int downstream = 0, cheaper = 0;
    for (size_t k = 0; k < kFrames; ++k) {
      const StepResult& a = own[k];
      const StepResult& b = held[k];
      ASSERT_EQ(a.ok, b.ok) << k;
      EXPECT_EQ(a.ego_pose.translation(), b.ego_pose.translation()) << k;
      EXPECT_EQ(a.plan_poses, b.plan_poses) << k;
      EXPECT_EQ(a.acceleration, b.acceleration) << k;
      ASSERT_EQ(a.objects.size(), b.objects.size()) << k;
      for (size_t j = 0; j < a.objects.size(); ++j) {
        EXPECT_EQ(a.objects[j].L.translation(), b.objects[j].L.translation())
            << k;
      }
      ASSERT_EQ(a.predictions.size(), b.predictions.size()) << k;
      for (size_t j = 0; j < a.predictions.size(); ++j) {
        ASSERT_EQ(a.predictions[j].poses.size(), b.predictions[j].poses.size());
        for (size_t i = 0; i < a.predictions[j].poses.size(); ++i) {
          EXPECT_EQ(a.predictions[j].poses[i].translation(),
                    b.predictions[j].poses[i].translation())
              << k;
        }
      }
      ASSERT_EQ(a.stages.size(), b.stages.size()) << k;
      for (size_t s = 0; s < a.stages.size(); ++s) {
        EXPECT_EQ(a.stages[s].iterations, b.stages[s].iterations) << k;
        if (s == 0) {  // the estimation stage: the whole window
          EXPECT_EQ(a.stages[s].final_cost, b.stages[s].final_cost) << k;
          continue;
        }
        ++downstream;
        cheaper += a.stages[s].initial_cost < b.stages[s].initial_cost;
        const double decrease_a =
            a.stages[s].initial_cost - a.stages[s].final_cost;
        const double decrease_b =
            b.stages[s].initial_cost - b.stages[s].final_cost;
        EXPECT_NEAR(
            decrease_a, decrease_b, 1e-9 * (1.0 + b.stages[s].initial_cost))
            << k << " " << s;
      }
    }
    EXPECT_GE(downstream, static_cast<int>(kFrames));
    // The held estimation factors' cost is no longer in a downstream stage's.
    EXPECT_EQ(cheaper, downstream);
  }
}

// DynoJeppConfig::native_downstream: the downstream stages minimised by
// SchurLmSolve (exact LM steps over the envelope of J^T J) instead of
// ceres::Solve with SPARSE_SCHUR on the sub-problem are the same solves up to
// round-off. Open loop on the recorded frames for the three staged configs:
// the plans, commands and predictions stay at round-off distance, the cost
// decreases agree, the successful steps agree in sum within 5 %, and the
// estimates are not touched (directed: bit for bit).
TEST(DynoJeppSystemTest, NativeDownstreamSolvesAsCeres) {
  const Recording& rec = DirectedRun();
  constexpr size_t kFrames = 60;
  EXPECT_TRUE(DynoJeppConfig().native_downstream);
  for (FlowConfig flow : {FlowConfig::kDirected,
                          FlowConfig::kDecoupled,
                          FlowConfig::kCooperative}) {
    SCOPED_TRACE(static_cast<int>(flow));
    const auto run = [&](bool native) {
      return Replay(
          rec,
          flow,
          false,
          [=](DynoJeppConfig* c) { c->native_downstream = native; },
          kFrames);
    };
    const std::vector<StepResult> ours = run(true);
    const std::vector<StepResult> ceres_run = run(false);
    ASSERT_EQ(ours.size(), kFrames);
    ASSERT_EQ(ceres_run.size(), kFrames);
    int downstream = 0, same_iterations = 0;
    double plan = 0.0, prediction = 0.0, command = 0.0, decrease = 0.0;
    int steps_ours = 0, steps_ceres = 0;
    for (size_t k = 0; k < kFrames; ++k) {
      const StepResult& a = ours[k];
      const StepResult& b = ceres_run[k];
      ASSERT_EQ(a.ok, b.ok) << k;
      if (flow == FlowConfig::kDirected) {
        EXPECT_EQ(a.ego_pose.translation(), b.ego_pose.translation()) << k;
      }
      ASSERT_EQ(a.plan_poses.size(), b.plan_poses.size()) << k;
      for (size_t i = 0; i < a.plan_poses.size(); ++i)
        plan = std::max(plan, (a.plan_poses[i] - b.plan_poses[i]).norm());
      command = std::max(command, (a.acceleration - b.acceleration).norm());
      ASSERT_EQ(a.predictions.size(), b.predictions.size()) << k;
      for (size_t j = 0; j < a.predictions.size(); ++j) {
        ASSERT_EQ(a.predictions[j].poses.size(), b.predictions[j].poses.size());
        for (size_t i = 0; i < a.predictions[j].poses.size(); ++i) {
          prediction = std::max(prediction,
                                (a.predictions[j].poses[i].translation() -
                                 b.predictions[j].poses[i].translation())
                                    .norm());
        }
      }
      ASSERT_EQ(a.stages.size(), b.stages.size()) << k;
      for (size_t s = 1; s < a.stages.size(); ++s) {
        ++downstream;
        same_iterations +=
            a.stages[s].successful_steps == b.stages[s].successful_steps;
        steps_ours += a.stages[s].successful_steps;
        steps_ceres += b.stages[s].successful_steps;
        const double decrease_a =
            a.stages[s].initial_cost - a.stages[s].final_cost;
        const double decrease_b =
            b.stages[s].initial_cost - b.stages[s].final_cost;
        decrease = std::max(decrease,
                            std::abs(decrease_a - decrease_b) /
                                (1.0 + b.stages[s].initial_cost));
      }
    }
    std::cout << "downstream stages: " << downstream
              << ", with Ceres' successful steps " << same_iterations
              << "; successful steps " << steps_ours << " (Ceres "
              << steps_ceres << "); largest differences: plan " << plan
              << " m, command " << command << ", prediction " << prediction
              << " m, relative cost decrease " << decrease << "\n";
    // Measured: plans 2.8e-9 m, commands 7.8e-10, predictions 2e-14 m,
    // cost decreases 3.8e-9 apart. The stages are solved to round-off
    // (function tolerance 1e-15), so their last steps are accepted or
    // rejected on round-off: half the stages end a step or two apart
    // (successful steps 629 / 622 / 712 against Ceres' 653 / 625 / 736;
    // Ceres' own counts vary by a few from build to build, probably its
    // address-ordered elimination groups); the per-iteration agreement is
    // SchurLm.ExactSolversIterateAsCeres'.
    EXPECT_GE(downstream, static_cast<int>(kFrames));
    EXPECT_NEAR(steps_ours, steps_ceres, 0.05 * steps_ceres);
    EXPECT_LT(plan, 1e-6);
    EXPECT_LT(command, 1e-6);
    EXPECT_LT(prediction, 1e-6);
    EXPECT_LT(decrease, 1e-7);
  }
}

// The estimation stage's step limit (README "Performance", session 9):
// StageOptions::max_successful_steps with the first step undamped
// (initial_trust_region_radius 1e8), and object_refinement_steps after one
// step (all three off by default). Against the stage solved to tight
// tolerances (TestConfig), open loop on the recorded frames: the ego and the
// objects' newest frame-to-frame motions are as accurate with two steps and
// with one; one step at Ceres' initial radius (1e4) leaves the motions
// behind; the refinement holds the ego, moves the objects and brings their
// motions back to the converged error.
TEST(DynoJeppSystemTest, EstimationStepLimitKeepsTheEstimate) {
  const Recording& rec = DirectedRun();
  const size_t kFrames = rec.frames.size();  // 100
  const DynoJeppConfig defaults;
  EXPECT_EQ(defaults.estimation_stage.max_successful_steps, 0);
  EXPECT_EQ(defaults.estimation_stage.initial_trust_region_radius, 0.0);
  EXPECT_EQ(defaults.object_refinement_steps, 0);
  const auto run = [&](int steps, double radius, int refinement) {
    return Replay(
        rec,
        FlowConfig::kDirected,
        false,
        [=](DynoJeppConfig* c) {
          c->estimation_stage.max_successful_steps = steps;
          c->estimation_stage.initial_trust_region_radius = radius;
          c->object_refinement_steps = refinement;
        },
        kFrames);
  };
  constexpr double radius = 1e8;
  constexpr int kRefinement = 2;
  const std::vector<StepResult> two = run(2, radius, 0);
  const std::vector<StepResult> converged = run(0, radius, 0);
  const std::vector<StepResult> one = run(1, radius, 0);
  const std::vector<StepResult> fast = run(1, radius, kRefinement);
  const std::vector<StepResult> damped = run(1, 0.0, 0);  // the solver's 1e4
  struct Errors {
    double position = 0.0;  // mean |t - t_true| (m)
    double motion = 0.0;    // mean rotation error of the newest ^W H (deg)
    int motions = 0;
    int iterations = 0;
  };
  const auto gt_objects = GroundTruthObjectPoses(rec.ground_truth);
  const auto errors = [&](const std::vector<StepResult>& r) {
    Errors e;
    EXPECT_EQ(r.size(), kFrames);
    for (size_t k = 0; k < r.size(); ++k) {
      // (Open loop, a plan can fail where the recorded path was not
      // planned with these estimates; the estimate is there either way.)
      EXPECT_FALSE(r[k].stages.empty()) << k << ": " << r[k].reason;
      if (r[k].stages.empty()) continue;
      e.iterations += r[k].stages[0].iterations;
      e.position += (r[k].ego_pose.translation() -
                     rec.ground_truth[k].T_world_body.translation())
                        .norm();
      for (const ObjectEstimate& o : r[k].objects) {
        if (!o.in_view || !o.frame_to_frame || o.frame != r[k].frame)
          continue;
        const auto gt = gt_objects.find(o.object);
        if (gt == gt_objects.end()) continue;
        const auto now = gt->second.find(o.frame);
        const auto before = gt->second.find(o.frame - 1);
        if (now == gt->second.end() || before == gt->second.end()) continue;
        const SE3d truth = now->second * before->second.inverse();
        e.motion += RotationAngleDeg(truth.inverse() * *o.frame_to_frame);
        ++e.motions;
      }
    }
    e.position /= static_cast<double>(r.size());
    if (e.motions > 0) e.motion /= e.motions;
    return e;
  };
  // The first frame the refinement changes: until then the runs are the
  // same, and there the ego is bit for bit the one step's.
  size_t refined = kFrames;
  for (size_t k = 0; k < kFrames; ++k) {
    ASSERT_FALSE(fast[k].stages.empty());
    ASSERT_FALSE(one[k].stages.empty());
    ASSERT_FALSE(two[k].stages.empty());
    const SolveReport& f = fast[k].stages[0];
    const SolveReport& s = one[k].stages[0];
    const SolveReport& t = two[k].stages[0];
    // Ceres counts iteration 0 as a successful step.
    EXPECT_EQ(s.successful_steps, 2) << k;
    EXPECT_EQ(s.termination, ceres::USER_SUCCESS) << k;
    EXPECT_LE(t.successful_steps, 3) << k;
    EXPECT_LE(f.successful_steps, 2 + 1 + kRefinement) << k;
    if (refined == kFrames && f.rounds > s.rounds) refined = k;
  }
  ASSERT_LT(refined, kFrames);
  EXPECT_EQ(fast[refined].ego_pose.translation(),
            one[refined].ego_pose.translation());
  EXPECT_EQ(fast[refined].ego_pose.rotation().coeffs(),
            one[refined].ego_pose.rotation().coeffs());
  // Later the objects part (and the ego follows through the next frames'
  // steps).
  double moved = 0.0;
  for (size_t k = refined; k < kFrames; ++k) {
    if (fast[k].objects.size() != one[k].objects.size()) continue;
    for (size_t j = 0; j < fast[k].objects.size(); ++j) {
      moved = std::max(
          moved, PoseDistance(fast[k].objects[j].L, one[k].objects[j].L));
    }
  }
  EXPECT_GT(moved, 1e-4);

  const Errors e2 = errors(two), ec = errors(converged), e1 = errors(one),
               ef = errors(fast), ed = errors(damped);
  std::cout << "first refined frame " << refined
            << " (objects moved by up to " << moved
            << " later)\nestimation iterations: converged " << ec.iterations
            << ", two steps " << e2.iterations << ", one step "
            << e1.iterations << ", one step + refinement " << ef.iterations
            << ", one damped step " << ed.iterations
            << "\nmean position error (mm): " << 1e3 * ec.position << ", "
            << 1e3 * e2.position << ", " << 1e3 * e1.position << ", "
            << 1e3 * ef.position << ", " << 1e3 * ed.position
            << "\nmean motion rotation error (deg, " << e2.motions
            << " motions): " << ec.motion << ", " << e2.motion << ", "
            << e1.motion << ", " << ef.motion << ", " << ed.motion << "\n";
  ASSERT_GT(e2.motions, static_cast<int>(kFrames) / 3);
  // Measured (converged / two / one / one + refinement / damped):
  // iterations 1785 / 300 / 200 / 373 / 200; position 7.27 / 7.24 / 7.18 /
  // 7.18 / 7.14 mm; newest motions 0.289 / 0.290 / 0.314 / 0.285 / 0.863
  // deg (57 motions).
  EXPECT_LT(e2.iterations, ec.iterations / 3);
  EXPECT_LT(ef.iterations, ec.iterations / 3);
  for (const Errors* e : {&e2, &e1, &ef}) {
    EXPECT_LT(e->position, 1.05 * ec.position);
  }
  EXPECT_LT(e2.motion, 1.1 * ec.motion);
  EXPECT_LT(ef.motion, 1.1 * ec.motion);
  EXPECT_LT(ef.motion, e1.motion);
  EXPECT_LT(e1.motion, 1.2 * ec.motion);
  EXPECT_GT(ed.motion, 2.0 * e1.motion);

  DynoJeppConfig bad = TestConfig(
      rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
  bad.estimation_stage.max_successful_steps = -1;
  EXPECT_THROW(DynoJeppSystem(bad, rec.esdf.get()), std::invalid_argument);
  bad.estimation_stage.max_successful_steps = 1;
  bad.object_refinement_steps = -1;
  EXPECT_THROW(DynoJeppSystem(bad, rec.esdf.get()), std::invalid_argument);
  bad.object_refinement_steps = 1;
  for (double r :
       {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    bad.planning_stage.initial_trust_region_radius = r;
    EXPECT_THROW(DynoJeppSystem(bad, rec.esdf.get()), std::invalid_argument)
        << r;
  }
}

TEST(DynoJeppSystemTest, UndirectedPlanningMovesTheEstimate) {
  const double diff =
      MaxEstimateDifference(Replay(DirectedRun(), FlowConfig::kUndirected));
  std::cout << "undirected vs estimation-only: max difference " << diff << "\n";
  EXPECT_GT(diff, 1e-3);
}

TEST(DynoJeppSystemTest, DecoupledAgreesWithDirectedOnEstimation) {
  const std::vector<StepResult> decoupled =
      Replay(DirectedRun(), FlowConfig::kDecoupled);
  for (const StepResult& r : decoupled) {
    EXPECT_TRUE(r.ok) << r.reason;
    EXPECT_TRUE(r.downstream_solve.has_value());
    // Both stages' sources are constant: costs from Ceres' summaries.
    for (const SolveReport& st : r.stages)
      EXPECT_EQ(st.true_cost_evaluations, 0);
  }
  const double diff = MaxEstimateDifference(decoupled);
  std::cout << "decoupled vs estimation-only: max difference " << diff << "\n";
  EXPECT_LT(diff, 1e-6);
}

TEST(DynoJeppSystemTest, CooperativeMovesPredictionsNotEstimates) {
  const Recording& rec = DirectedRun();
  const std::vector<StepResult> coop = Replay(rec, FlowConfig::kCooperative);
  const std::vector<StepResult> directed = Replay(rec, FlowConfig::kDirected);
  // Cooperation never moves an estimate (estimation is upstream of the
  // prediction <-> planning game), over the whole run.
  const double diff = MaxEstimateDifference(coop);
  std::cout << "cooperative vs estimation-only: max difference " << diff
            << "\n";
  EXPECT_LT(diff, 1e-6);
  // Where the plan comes within d_ros of a prediction, the cooperative
  // prediction lies farther from the (cooperative) plan than the directed
  // prediction of the same step.
  int active = 0, farther = 0;
  double max_push = 0.0;
  for (size_t k = 0; k < coop.size(); ++k) {
    ASSERT_TRUE(coop[k].ok) << coop[k].reason;
    if (!coop[k].predictions.empty()) {
      EXPECT_GT(coop[k].num_prediction_factors, 0);
      EXPECT_GT(coop[k].num_cooperative_factors, 0);
    }
    for (const ObjectPrediction& pc : coop[k].predictions) {
      const ObjectPrediction* pd = nullptr;
      for (const ObjectPrediction& p : directed[k].predictions)
        if (p.object == pc.object) pd = &p;
      ASSERT_NE(pd, nullptr);
      for (size_t i = 0; i < pc.poses.size() && i < coop[k].plan_poses.size();
           ++i) {
        const Eigen::Vector2d x = coop[k].plan_poses[i].head<2>();
        const double dc = (pc.poses[i].translation().head<2>() - x).norm();
        const double dd = (pd->poses[i].translation().head<2>() - x).norm();
        if (dd < pc.d_ros - 1e-3) {
          ++active;
          farther += dc > dd;
          max_push = std::max(max_push, dc - dd);
        }
      }
    }
  }
  std::cout << "cooperative: " << active << " active pairs, " << farther
            << " pushed away, max push " << max_push << " m\n";
  EXPECT_GT(active, 0);
  EXPECT_GE(farther, 0.9 * active);
  EXPECT_GT(max_push, 1e-3);
}

const sim::ObjectGroundTruth* TrueObject(const Recording& rec,
                                         int64_t k,
                                         int64_t object) {
  if (k < 0 || k >= static_cast<int64_t>(rec.ground_truth.size()))
    return nullptr;
  for (const auto& o : rec.ground_truth[k].objects)
    if (o.object_id == object) return &o;
  return nullptr;
}

// In `directed` the prediction is the constant-velocity roll-out of the last
// two motion estimates (the smoothing factors' optimum; the static hinges
// are inactive in the aisle and nothing downstream pulls on it), and that
// roll-out matches the object's true future within a bound derived from the
// estimation noise. The object drives at a constant 0.8 m/s; displacements
// are compared from frame k, both at the prediction's anchor (p.L_e, the
// estimator's object-centre frame L_c; the estimated pose at k is H_k L_c).
TEST(DynoJeppSystemTest, ConstantVelocityPredictionMatchesTheTrueFuture) {
  const Recording& rec = DirectedRun();
  // Frames of each object's track: the first predictions rest on the very
  // first motion estimates (two frames), which are not what is tested.
  constexpr int kWarmUp = 3;
  std::map<int64_t, int64_t> first_seen;
  std::vector<Eigen::Vector2d> position_error;
  std::vector<double> e1, e3;
  double rollout = 0.0;
  int conservative = 0;
  for (const StepResult& r : rec.results) {
    for (const ObjectPrediction& p : r.predictions) {
      if (p.last_estimate_frame != r.frame) continue;
      first_seen.emplace(p.object, r.frame);
      // A fresh track is predicted by the conservative centroid roll-out
      // until TrackGate trusts its motion (prediction/track_gate.h; tested
      // in test/prediction/track_gate_test.cc): here its first frames.
      if (!p.trusted_motion) {
        ++conservative;
        EXPECT_LT(r.frame - first_seen[p.object], 10) << r.frame;
        continue;
      }
      const ObjectEstimate* est = nullptr;
      for (const ObjectEstimate& o : r.objects)
        if (o.object == p.object) est = &o;
      ASSERT_NE(est, nullptr);
      ASSERT_TRUE(est->frame_to_frame.has_value());
      // The roll-out H_{k+i} = W^i H_k, W the last frame-to-frame motion.
      SE3d H = est->H;
      for (size_t i = 0; i < p.motions.size(); ++i) {
        H = *est->frame_to_frame * H;
        rollout = std::max(rollout, PoseDistance(H, p.motions[i]));
      }
      if (r.frame - first_seen[p.object] < kWarmUp) continue;
      const sim::ObjectGroundTruth* now = TrueObject(rec, r.frame, p.object);
      ASSERT_NE(now, nullptr);
      position_error.push_back(
          (est->L.translation() - now->T_world_object.translation()).head<2>());
      for (int i : {10, 30}) {
        const sim::ObjectGroundTruth* later =
            TrueObject(rec, r.frame + i, p.object);
        if (later == nullptr) continue;
        const Eigen::Vector2d pred =
            (p.poses[i - 1].translation() - (est->H * p.L_e).translation())
                .head<2>();
        const Eigen::Vector2d truth = (later->T_world_object.translation() -
                                       now->T_world_object.translation())
                                          .head<2>();
        (i == 10 ? e1 : e3).push_back((pred - truth).norm());
      }
    }
  }
  std::cout << "prediction vs the roll-out of the last two estimates: max "
            << rollout << "\n";
  EXPECT_LT(rollout, 1e-6);
  EXPECT_GE(conservative, 1);

  // The noise level: the scatter of the estimated position about its mean
  // offset from the true centre (the depth noise is 0.1 m per point).
  ASSERT_GT(position_error.size(), 20u);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& e : position_error) mean += e / position_error.size();
  double var = 0.0;
  for (const auto& e : position_error)
    var += (e - mean).squaredNorm() / position_error.size();
  const double sigma_p = std::sqrt(var);
  // A velocity from two independent positions has error sqrt(2) sigma_p per
  // frame, 10 sqrt(2) sigma_p at 1 s; the smoothing factors (Eq. 7) must do
  // clearly better than that unsmoothed bound in the median, and no
  // prediction may exceed 3 of it (1 s) or 3 times its 3 s value / 2.
  const double unsmoothed_1s = 10.0 * std::sqrt(2.0) * sigma_p;
  ASSERT_GT(e1.size(), 20u);
  ASSERT_GT(e3.size(), 10u);
  std::sort(e1.begin(), e1.end());
  std::sort(e3.begin(), e3.end());
  std::cout << "position noise sigma_p " << sigma_p << " m (mean offset "
            << mean.transpose() << "); unsmoothed 1 s bound " << unsmoothed_1s
            << " m\n"
            << "prediction error 1 s ahead: median " << e1[e1.size() / 2]
            << " max " << e1.back() << " m; 3 s ahead: median "
            << e3[e3.size() / 2] << " max " << e3.back() << " m\n";
  EXPECT_LT(sigma_p, 0.03);
  EXPECT_LT(e1[e1.size() / 2], 0.5 * unsmoothed_1s);
  EXPECT_LT(e1[e1.size() / 2], 0.1);  // "a few cm" at 1 s, 0.8 m travelled
  EXPECT_LT(e1.back(), 3.0 * unsmoothed_1s);
  EXPECT_LT(e3[e3.size() / 2], 0.5 * 3.0 * unsmoothed_1s);
  EXPECT_LT(e3.back(), 3.0 * 3.0 * unsmoothed_1s);
}

// An object that leaves the field of view keeps being predicted from its
// last estimate for max_unseen_seconds (first from its motion blocks in the
// window, then from constant copies once they left it), then is dropped;
// when it is measured again it joins as a new track once it has two motions.
// The same measurements with the object's points removed for frames
// [gap_begin, gap_end).
TEST(DynoJeppSystemTest, UnseenObjectsArePredictedForAWhileAndRejoin) {
  const Recording& rec = DirectedRun();
  const int64_t gap_begin = 56, gap_end = 82;
  ASSERT_LT(gap_end + 3, static_cast<int64_t>(rec.frames.size()));
  for (int64_t k = gap_begin - 2; k <= gap_end + 1; ++k)
    ASSERT_FALSE(rec.frames[k].object_points.empty()) << k;
  for (const double unseen : {0.5, 2.0}) {
    DynoJeppConfig c = TestConfig(
        rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
    c.prediction.max_unseen_seconds = unseen;
    DynoJeppSystem system(c, rec.esdf.get());
    const auto& sc = rec.scenario.config;
    ASSERT_TRUE(system
                    .SetGoal(Eigen::Vector2d(sc.ego_start.x, sc.ego_start.y),
                             Eigen::Vector3d(sc.ego_goal.x, sc.ego_goal.y, 0))
                    .ok());
    const int64_t last_predicted =
        gap_begin - 1 + static_cast<int64_t>(std::lround(unseen / c.mpc.dt));
    double worst = 0.0;
    for (int64_t k = 0; k <= gap_end + 2; ++k) {
      StepInput in = StepInputFromSim(rec.frames[k]);
      in.object_radii = rec.radii;
      if (k >= gap_begin && k < gap_end) {
        std::vector<PointObservation> kept;
        for (const PointObservation& p : in.frame.points)
          if (p.object_id == kStaticObject) kept.push_back(p);
        in.frame.points = kept;
      }
      const StepResult r = system.Step(in);
      ASSERT_TRUE(r.ok) << "step " << k << ": " << r.reason;
      if (k < gap_begin) continue;
      if (k <= last_predicted) {
        ASSERT_EQ(r.predictions.size(), 1u) << "step " << k;
        const ObjectPrediction& p = r.predictions[0];
        EXPECT_EQ(p.last_estimate_frame, gap_begin - 1) << "step " << k;
        ASSERT_EQ(p.frames.size(), static_cast<size_t>(c.mpc.horizon));
        EXPECT_EQ(p.frames.front(), k + 1);
        EXPECT_EQ(r.num_planning_factors > 0, true);
        // The extrapolation from the last estimate still tracks the truth.
        // At the prediction's anchor (the object-centre frame p.L_e).
        const SE3d L_last =
            system.estimator().Motion(p.object, gap_begin - 1).value() * p.L_e;
        const Eigen::Vector2d pred =
            (p.poses[0].translation() - L_last.translation()).head<2>();
        const Eigen::Vector2d truth =
            (TrueObject(rec, k + 1, p.object)->T_world_object.translation() -
             TrueObject(rec, gap_begin - 1, p.object)
                 ->T_world_object.translation())
                .head<2>();
        worst = std::max(worst, (pred - truth).norm());
      } else if (k <= gap_end) {
        // Dropped; at gap_end the object is back with one motion only.
        EXPECT_TRUE(r.predictions.empty()) << "step " << k;
      } else {
        ASSERT_EQ(r.predictions.size(), 1u) << "step " << k;
        EXPECT_EQ(r.predictions[0].last_estimate_frame, k);
      }
    }
    std::cout << "unseen for up to " << unseen
              << " s: worst extrapolation error " << worst << " m\n";
    EXPECT_LT(worst, 0.1 + 0.1 * unseen);
  }
}

// Failures give the braking command and a reason, never garbage.
TEST(DynoJeppSystemTest, FailedSolveBrakes) {
  const Recording& rec = DirectedRun();
  DynoJeppConfig c = TestConfig(
      rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
  const auto& sc = rec.scenario.config;
  const Eigen::Vector2d start(sc.ego_start.x, sc.ego_start.y);
  const Eigen::Vector3d goal(sc.ego_goal.x, sc.ego_goal.y, 0.0);
  {
    // An iteration limit of 0.
    DynoJeppConfig zero = c;
    zero.solver.max_num_iterations = 0;
    DynoJeppSystem system(zero, rec.esdf.get());
    ASSERT_TRUE(system.SetGoal(start, goal).ok());
    for (int k = 0; k < 3; ++k) {
      StepInput in = StepInputFromSim(rec.frames[k]);
      in.velocity = Eigen::Vector2d(0.5, 0.2);
      const StepResult r = system.Step(in);
      EXPECT_FALSE(r.ok);
      EXPECT_NE(r.reason.find("no iteration"), std::string::npos) << r.reason;
      EXPECT_TRUE(
          r.acceleration.isApprox(BrakingAcceleration(zero.mpc, in.velocity)));
      EXPECT_EQ(r.plan_poses.size(), static_cast<size_t>(zero.mpc.horizon));
    }
  }
  {
    // NaN injected into a measurement: the estimator refuses the frame.
    DynoJeppSystem system(c, rec.esdf.get());
    ASSERT_TRUE(system.SetGoal(start, goal).ok());
    ASSERT_TRUE(system.Step(StepInputFromSim(rec.frames[0])).ok);
    StepInput bad = StepInputFromSim(rec.frames[1]);
    bad.frame.points[0].p_camera.x() = std::nan("");
    bad.velocity = Eigen::Vector2d(0.4, 0.0);
    const StepResult r = system.Step(bad);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find("estimation"), std::string::npos) << r.reason;
    EXPECT_TRUE(r.acceleration.allFinite());
    EXPECT_TRUE(
        r.acceleration.isApprox(BrakingAcceleration(c.mpc, bad.velocity)));
    // A NaN velocity: zero command.
    StepInput nan_v = StepInputFromSim(rec.frames[1]);
    nan_v.velocity[0] = std::nan("");
    const StepResult rv = system.Step(nan_v);
    EXPECT_FALSE(rv.ok);
    EXPECT_TRUE(rv.acceleration.isZero());
  }
  {
    // No global path to the goal: brake with the planner's reason.
    DynoJeppSystem system(c, rec.esdf.get());
    EXPECT_FALSE(system.SetGoal(start, Eigen::Vector3d(-5.0, -5.0, 0.0)).ok());
    const StepResult r = system.Step(StepInputFromSim(rec.frames[0]));
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find("no global path"), std::string::npos) << r.reason;
  }
}

}  // namespace
}  // namespace dynojepp
