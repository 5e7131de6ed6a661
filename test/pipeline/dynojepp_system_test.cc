#include "dynojepp/pipeline/dynojepp_system.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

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
  return std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/" + name +
         ".yaml";
}

// Tight tolerances everywhere: the equalities below compare converged
// solves (DESIGN.md §2: Ceres' defaults stop up to 9e-5 short).
void Tighten(ceres::Solver::Options* o) {
  o->function_tolerance = 1e-15;
  o->gradient_tolerance = 1e-14;
  o->parameter_tolerance = 1e-13;
  o->max_num_iterations = 300;
}

DynoJeppConfig TestConfig(const sim::SimulatorConfig& sim_config,
                          double resolution,
                          FlowConfig flow) {
  DynoJeppConfig c = SimDynoJeppConfig(sim_config, resolution, flow);
  Tighten(&c.solver);
  Tighten(&c.estimator.solver);
  c.max_rounds = 20;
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
    r->esdf = std::make_unique<Esdf>(r->map);
    sim::Simulator simulator(r->scenario.config, r->map);
    DynoJeppController controller(
        TestConfig(r->scenario.config, r->map.resolution, FlowConfig::kDirected),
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
std::vector<StepResult> Replay(const Recording& rec, FlowConfig flow) {
  DynoJeppSystem system(
      TestConfig(rec.scenario.config, rec.map.resolution, flow),
      rec.esdf.get());
  const auto& c = rec.scenario.config;
  EXPECT_TRUE(system
                  .SetGoal(Eigen::Vector2d(c.ego_start.x, c.ego_start.y),
                           Eigen::Vector3d(c.ego_goal.x, c.ego_goal.y, 0.0))
                  .ok());
  std::vector<StepResult> out;
  for (const sim::Frame& f : rec.frames) {
    StepInput in = StepInputFromSim(f);
    in.object_radii = rec.radii;
    out.push_back(system.Step(in));
  }
  return out;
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
    const DynoJeppConfig c =
        TestConfig(rec.scenario.config, rec.map.resolution, FlowConfig::kDirected);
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

// Largest difference between a run's per-step estimates (ego and in-view
// objects) and the estimation-only reference.
double MaxEstimateDifference(const std::vector<StepResult>& results) {
  const Reference& ref = EstimationOnly();
  double worst = 0.0;
  EXPECT_EQ(results.size(), ref.poses.size());
  for (size_t k = 0; k < results.size() && k < ref.poses.size(); ++k) {
    worst = std::max(worst, PoseDistance(results[k].ego_pose, ref.poses[k]));
    for (const ObjectEstimate& o : results[k].objects) {
      if (!o.in_view) continue;
      auto it = ref.objects[k].find(o.object);
      EXPECT_NE(it, ref.objects[k].end());
      if (it != ref.objects[k].end())
        worst = std::max(worst, PoseDistance(o.L, it->second));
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
  // The object is in view from the first frames on.
  EXPECT_GT(with_prediction, kSteps - 5);
  // The robot made progress towards the goal (east).
  EXPECT_GT(rec.ground_truth.back().ego_pose.x,
            rec.scenario.config.ego_start.x + 3.0);
}

TEST(DynoJeppSystemTest, DirectedEstimatesEqualEstimationOnly) {
  const double diff = MaxEstimateDifference(DirectedRun().results);
  std::cout << "directed vs estimation-only: max difference " << diff << "\n";
  EXPECT_LT(diff, 1e-6);
}

TEST(DynoJeppSystemTest, UndirectedPlanningMovesTheEstimate) {
  const double diff =
      MaxEstimateDifference(Replay(DirectedRun(), FlowConfig::kUndirected));
  std::cout << "undirected vs estimation-only: max difference " << diff
            << "\n";
  EXPECT_GT(diff, 1e-3);
}

TEST(DynoJeppSystemTest, DecoupledAgreesWithDirectedOnEstimation) {
  const std::vector<StepResult> decoupled =
      Replay(DirectedRun(), FlowConfig::kDecoupled);
  for (const StepResult& r : decoupled) {
    EXPECT_TRUE(r.ok) << r.reason;
    EXPECT_TRUE(r.downstream_solve.has_value());
  }
  const double diff = MaxEstimateDifference(decoupled);
  std::cout << "decoupled vs estimation-only: max difference " << diff << "\n";
  EXPECT_LT(diff, 1e-6);
}

TEST(DynoJeppSystemTest, CooperativeMovesPredictionsNotEstimates) {
  const Recording& rec = DirectedRun();
  const std::vector<StepResult> coop =
      Replay(rec, FlowConfig::kCooperative);
  const std::vector<StepResult> directed =
      Replay(rec, FlowConfig::kDirected);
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
    EXPECT_GT(coop[k].num_prediction_factors, 0);
    if (!coop[k].predictions.empty()) {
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
        const double dc =
            (pc.poses[i].translation().head<2>() - x).norm();
        const double dd =
            (pd->poses[i].translation().head<2>() - x).norm();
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

// The object drives at a constant 0.8 m/s once it has accelerated: predicted
// displacements match the true ones (compared as displacements from frame k,
// since L_e sits at the centroid of the visible points, not the centre).
TEST(DynoJeppSystemTest, ConstantVelocityPredictionMatchesTheTrueFuture) {
  const Recording& rec = DirectedRun();
  std::vector<double> e1, e3;
  for (const StepResult& r : rec.results) {
    if (r.frame < 20) continue;  // accelerating / first estimates
    for (const ObjectPrediction& p : r.predictions) {
      if (p.last_estimate_frame != r.frame) continue;
      const sim::ObjectGroundTruth* now = nullptr;
      for (const auto& o : rec.ground_truth[r.frame].objects)
        if (o.object_id == p.object) now = &o;
      ASSERT_NE(now, nullptr);
      // The estimated pose at k: one step back from the first prediction.
      SE3d est_k;
      for (const ObjectEstimate& o : r.objects)
        if (o.object == p.object) est_k = o.L;
      for (int i : {10, 30}) {
        const int64_t t = r.frame + i;
        if (t >= static_cast<int64_t>(rec.ground_truth.size())) continue;
        const sim::ObjectGroundTruth* later = nullptr;
        for (const auto& o : rec.ground_truth[t].objects)
          if (o.object_id == p.object) later = &o;
        ASSERT_NE(later, nullptr);
        const Eigen::Vector2d pred = (p.poses[i - 1].translation() -
                                      est_k.translation()).head<2>();
        const Eigen::Vector2d truth = (later->T_world_object.translation() -
                                       now->T_world_object.translation())
                                          .head<2>();
        (i == 10 ? e1 : e3).push_back((pred - truth).norm());
      }
    }
  }
  ASSERT_GT(e1.size(), 20u);
  ASSERT_GT(e3.size(), 10u);
  std::sort(e1.begin(), e1.end());
  std::sort(e3.begin(), e3.end());
  std::cout << "prediction error 1 s ahead: median " << e1[e1.size() / 2]
            << " max " << e1.back() << " m; 3 s ahead: median "
            << e3[e3.size() / 2] << " max " << e3.back() << " m\n";
  EXPECT_LT(e1[e1.size() / 2], 0.1);
  EXPECT_LT(e1.back(), 0.3);
  EXPECT_LT(e3[e3.size() / 2], 0.3);
  EXPECT_LT(e3.back(), 0.9);
}

// Failures give the braking command and a reason, never garbage.
TEST(DynoJeppSystemTest, FailedSolveBrakes) {
  const Recording& rec = DirectedRun();
  DynoJeppConfig c = TestConfig(rec.scenario.config, rec.map.resolution,
                                FlowConfig::kDirected);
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
      EXPECT_TRUE(r.acceleration.isApprox(
          BrakingAcceleration(zero.mpc, in.velocity)));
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
