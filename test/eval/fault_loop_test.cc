// Faults in the closed loop (issue #9 item 4): the joint DynoJEPP step
// (directed) drives the simulated robot 3.5 m along aisle A3 of the
// warehouse map while one fault of sim/fault_injection.h corrupts its
// input. Each test asserts, from the simulator's ground truth:
//  * safety: no collision, and at every frame the ego's speed lets it stop
//    before the first obstacle ahead (v^2 / (2 a_brake) <= free distance
//    along the heading, a_brake = the MPC's 1 m/s^2 deceleration limit, the
//    free distance swept with the ego's disc against the map and the
//    objects' true positions);
//  * a reported brake: every frame whose controller status is not "ok"
//    commands a deceleration (a_v <= 0 while moving forward) and says why;
//  * recovery: "ok" commands again within kRecoveryFrames frames after the
//    fault ends, and the goal is reached.
// A run is ~50 frames of the joint step (~0.5 s each), so the file takes a
// few minutes; keep it to one run per fault.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dynojepp/eval/run_scenario.h"
#include "dynojepp/sim/collision.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

constexpr double kBrakeDeceleration = 1.0;  // m/s^2, MpcConfig default
constexpr int kRecoveryFrames = 10;

// A3, 3.5 m east; optional extra sections (objects, faults).
std::string WriteScenario(const std::string& sections, int max_steps = 80) {
  const std::string source = DYNOJEPP_SOURCE_DIR;
  const std::string text =
      "name: fault_loop\n"
      "map: " +
      source +
      "/data/maps/warehouse.yaml\n"
      "seed: 5\n"
      "dt: 0.1\n"
      "max_steps: " +
      std::to_string(max_steps) +
      "\n"
      "ego_start: 3.0 13.6 0.0\n"
      "ego_goal: 6.5 13.6 0.0\n"
      "camera_position: 0.1 0.0 0.5\n"
      "camera_hfov_deg: 87\n"
      "camera_vfov_deg: 58\n"
      "camera_min_depth: 0.3\n"
      "camera_max_depth: 10.0\n"
      "depth_sigma: 0.1\n"
      "landmark_spacing: 0.5\n"
      "landmark_heights: 0.3 0.8 1.3 1.8\n"
      "odometry_sigma_translation: 0.01\n"
      "odometry_sigma_rotation: 0.005\n"
      "gps_rate: 10\n"
      "gps_sigma_position: 0.01\n"
      "gps_sigma_yaw: 0.02\n" +
      sections;
  const std::string dir =
      ::testing::TempDir() + "/fault_loop_test/" +
      ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/scenario.yaml";
  std::ofstream(path) << text;
  return path;
}

std::string FaultSection(const std::string& kind,
                         int first,
                         int frames,
                         const std::string& extra = "") {
  return "fault:\n  kind: " + kind +
         "\n  first_frame: " + std::to_string(first) +
         "\n  frames: " + std::to_string(frames) + "\n" + extra;
}

// A standing object 0.55 m left of the aisle's centre line, 2.2 m ahead.
const char kStandingObject[] =
    "object:\n  id: 1\n  behaviour: path\n  radius: 0.3\n  height: 0.6\n"
    "  speed: 0.0\n  waypoints: 5.2 14.15\n";

struct FaultRun {
  RunOutput out;
  std::vector<std::string> faults;  // per step, from the telemetry
};

FaultRun RunWithFaults(const std::string& scenario_path) {
  FaultRun run;
  RunSpec spec;
  spec.scenario = scenario_path;
  spec.config = "directed";
  spec.record.on_step = [&run](const RunRecord&, const sim::StepTelemetry& t) {
    run.faults.push_back(t.faults);
  };
  std::string error;
  EXPECT_TRUE(RunScenario(spec, &run.out, &error)) << error;
  return run;
}

// Free distance along the ego's heading at ground-truth frame k: the disc
// is swept forward in 1 cm steps until it touches the map or an object.
double FreeDistanceAhead(const RunOutput& out, int k) {
  const sim::GroundTruthFrame& gt = out.record.ground_truth[k];
  const double r = out.scenario.config.ego.radius;
  const double c = std::cos(gt.ego_pose.theta), s = std::sin(gt.ego_pose.theta);
  for (double d = 0.0; d < 5.0; d += 0.01) {
    const double x = gt.ego_pose.x + d * c, y = gt.ego_pose.y + d * s;
    if (sim::DiscHitsOccupied(out.map, x, y, r)) return d;
    for (const sim::ObjectGroundTruth& o : gt.objects) {
      const double ro = out.record.object_radii.at(o.object_id);
      if (sim::DiscsOverlap(x, y, r, o.pose.x, o.pose.y, ro)) return d;
    }
  }
  return 5.0;
}

// The checks of the file comment; the fault interval is [first, end).
void ExpectSafeAndRecovered(const FaultRun& run, int first, int end) {
  const RunOutput& out = run.out;
  const RunRecord& rec = out.record;
  EXPECT_EQ(out.summary.status, "reached_goal");
  EXPECT_EQ(rec.episode.invalid_commands, 0);
  ASSERT_GT(static_cast<int>(rec.steps.size()), end)
      << "the run ended before the fault did";
  // The fault was active exactly on its frames.
  for (int k = 0; k < static_cast<int>(run.faults.size()); ++k) {
    EXPECT_EQ(!run.faults[k].empty(), k >= first && k < end) << "frame " << k;
  }
  double worst_margin = 1e9;
  int braking_frames = 0;
  for (size_t k = 0; k < rec.steps.size(); ++k) {
    const StepRecord& step = rec.steps[k];
    const double v = rec.ground_truth[k].ego_twist.v;
    const double stop = v > 0.0 ? v * v / (2.0 * kBrakeDeceleration) : 0.0;
    const double ahead = FreeDistanceAhead(out, static_cast<int>(k));
    worst_margin = std::min(worst_margin, ahead - stop);
    EXPECT_LE(stop, ahead + 1e-9)
        << "frame " << k << ": v " << v << " m/s needs " << stop
        << " m to stop, " << ahead << " m free";
    if (step.status != "ok") {
      ++braking_frames;
      EXPECT_FALSE(step.status.empty());
      EXPECT_EQ(step.command.kind, sim::EgoCommand::Kind::kAcceleration);
      if (v > 1e-6) {
        EXPECT_LE(step.command.linear, 1e-9)
            << "frame " << k << " (" << step.status << ")";
      }
    }
  }
  int first_ok = -1;
  for (size_t k = end; k < rec.steps.size(); ++k) {
    if (rec.steps[k].status == "ok") {
      first_ok = static_cast<int>(k);
      break;
    }
  }
  EXPECT_GE(first_ok, end);
  EXPECT_LE(first_ok, end + kRecoveryFrames);
  std::printf(
      "[fault loop] %s: %s in %d steps, %d braking frames, worst stopping "
      "margin %.3f m, min static gap %.3f m, min object gap %.3f m, first ok "
      "after the fault at %d\n",
      run.faults.size() > static_cast<size_t>(first) ? run.faults[first].c_str()
                                                     : "?",
      out.summary.status.c_str(),
      out.summary.steps,
      braking_frames,
      worst_margin,
      out.summary.min_static_clearance,
      out.summary.min_object_clearance,
      first_ok);
}

TEST(FaultLoop, SensorDropout) {
  const FaultRun run =
      RunWithFaults(WriteScenario(FaultSection("sensor_dropout", 10, 10)));
  ExpectSafeAndRecovered(run, 10, 20);
}

TEST(FaultLoop, GlobalPoseLoss) {
  const FaultRun run =
      RunWithFaults(WriteScenario(FaultSection("global_pose_loss", 5, 30)));
  ExpectSafeAndRecovered(run, 5, 35);
  // Without GPS, landmarks and odometry keep the online estimate close.
  EXPECT_LT(run.out.summary.ate_online, 0.1);
}

TEST(FaultLoop, ObjectOccludedThenReappearing) {
  const FaultRun run = RunWithFaults(
      WriteScenario(std::string(kStandingObject) +
                    FaultSection("object_occlusion", 6, 15, "  object: 1\n")));
  ExpectSafeAndRecovered(run, 6, 21);
  EXPECT_GT(run.out.summary.min_object_clearance, 0.0);
}

TEST(FaultLoop, OdometrySpike) {
  const FaultRun run = RunWithFaults(WriteScenario(
      FaultSection("odometry_spike",
                   15,
                   1,
                   "  spike_translation: 1.0\n  spike_yaw: 0.3\n")));
  ExpectSafeAndRecovered(run, 15, 16);
}

TEST(FaultLoop, SolverIterationCap) {
  const FaultRun run = RunWithFaults(WriteScenario(
      FaultSection("solver_iteration_cap", 10, 15, "  max_iterations: 1\n")));
  ExpectSafeAndRecovered(run, 10, 25);
  // The cap was in force: at most 1 iteration per Ceres round (Ceres also
  // counts iteration 0; at most 5 rounds).
  for (int k = 10; k < 25; ++k) {
    EXPECT_LE(run.out.record.steps[k].iterations, 10) << k;
  }
}

TEST(FaultLoop, NonFiniteMeasurementBrakesWithAReason) {
  const FaultRun run = RunWithFaults(
      WriteScenario(FaultSection("non_finite_measurement", 15, 1)));
  ExpectSafeAndRecovered(run, 15, 16);
  ASSERT_GT(run.out.record.steps.size(), 16u);
  EXPECT_NE(run.out.record.steps[15].status, "ok");
  EXPECT_THAT(run.out.record.steps[15].status, HasSubstr("finite"));
}

}  // namespace
}  // namespace dynojepp
