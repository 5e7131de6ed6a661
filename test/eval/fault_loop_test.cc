// Faults in the closed loop (issue #9 item 4): the joint DynoJEPP step
// (directed) drives the simulated robot 3.5 m along aisle A3 of the
// warehouse map while one fault of sim/fault_injection.h corrupts its
// input. Each test asserts, from the simulator's ground truth:
//  * safety: no collision, and at every frame the robot can still stop
//    without contact: the braking manoeuvre from its true state (v and
//    omega decelerating at the MPC's limits, 1 m/s^2 and 3 rad/s^2, the
//    pipeline's braking command) keeps a positive gap to the map and to the
//    objects' true positions;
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

constexpr double kBrakeDeceleration = 1.0;     // m/s^2, MpcConfig default
constexpr double kBrakeYawDeceleration = 3.0;  // rad/s^2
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
  std::vector<int> predicted;       // per step: objects with a prediction
};

FaultRun RunWithFaults(const std::string& scenario_path) {
  FaultRun run;
  RunSpec spec;
  spec.scenario = scenario_path;
  spec.config = "directed";
  spec.record.on_step = [&run](const RunRecord&, const sim::StepTelemetry& t) {
    run.faults.push_back(t.faults);
    run.predicted.push_back(static_cast<int>(t.predictions.size()));
  };
  std::string error;
  EXPECT_TRUE(RunScenario(spec, &run.out, &error)) << error;
  return run;
}

// The smallest gap (m) to the map and the objects' true positions along
// the braking manoeuvre from ground-truth frame k: v and omega decelerate
// at the MPC's limits (1 m/s^2, 3 rad/s^2, the pipeline's braking command)
// to a stop, integrated exactly in 10 ms steps; negative: it would collide.
double BrakingGap(const RunOutput& out, int k) {
  const sim::GroundTruthFrame& gt = out.record.ground_truth[k];
  const double r = out.scenario.config.ego.radius;
  sim::PlanarPose pose = gt.ego_pose;
  sim::Twist2 twist = gt.ego_twist;
  const double h = 0.01;
  double gap = 1e9;
  for (int i = 0; i < 1000; ++i) {
    gap = std::min(
        gap, sim::DistanceToOccupied(out.map, pose.x, pose.y, r + 2.0) - r);
    for (const sim::ObjectGroundTruth& o : gt.objects) {
      gap = std::min(gap,
                     std::hypot(pose.x - o.pose.x, pose.y - o.pose.y) - r -
                         out.record.object_radii.at(o.object_id));
    }
    if (twist.v == 0.0 && twist.omega == 0.0) break;
    const auto toward_zero = [h](double x, double rate) {
      return x > 0 ? std::max(0.0, x - rate * h) : std::min(0.0, x + rate * h);
    };
    twist.v = toward_zero(twist.v, kBrakeDeceleration);
    twist.omega = toward_zero(twist.omega, kBrakeYawDeceleration);
    pose = sim::IntegrateDiffDrive(pose, twist, h);
  }
  return gap;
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
    const double gap = BrakingGap(out, static_cast<int>(k));
    worst_margin = std::min(worst_margin, gap);
    const sim::PlanarPose& p = rec.ground_truth[k].ego_pose;
    EXPECT_GT(gap, 0.0)
        << "frame " << k << ": braking now from v " << v << " m/s, omega "
        << rec.ground_truth[k].ego_twist.omega << " rad/s at (" << p.x << ", "
        << p.y << ", " << p.theta << ") would collide (gap " << gap
        << " m); estimate error "
        << (step.T_world_body_est
                ? (step.T_world_body_est->translation().head<2>() -
                   Eigen::Vector2d(p.x, p.y))
                      .norm()
                : -1.0)
        << " m, status " << step.status;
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
      "[fault loop] %s: %s in %d steps, %d braking frames, worst braking "
      "gap %.3f m, min static gap %.3f m, min object gap %.3f m, first ok "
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

// The camera goes dark for 1 s while driving the open aisle: odometry and
// GPS carry the robot through.
TEST(FaultLoop, SensorDropout) {
  const FaultRun run =
      RunWithFaults(WriteScenario(FaultSection("sensor_dropout", 10, 10)));
  ExpectSafeAndRecovered(run, 10, 20);
}

// The camera goes dark for 1 s (frames 8..17) while the robot approaches a
// standing object it has seen. Prediction carries the object through the
// gap and, when it reappears (frame 18, a new keyframe with one sighting),
// the step keeps predicting it from the last pair of sightings before the
// gap until the new keyframe has two (DynoJeppSystem::FindAnchors). Before
// that fallback frame 18 had no prediction: its plan ignored the object,
// the swerve that followed passed 3.3 cm from the aisle wall at ~1 m/s and
// a full brake at frames 31..34 would have touched it (braking gap -0.01 to
// -0.03 m). Measured under ASan -O1: worst braking gap 0.231 m, min static
// gap 0.286 m, min object gap 0.488 m, an object prediction at every frame.
TEST(FaultLoop, SensorDropoutNearAStandingObject) {
  const FaultRun run = RunWithFaults(WriteScenario(
      std::string(kStandingObject) + FaultSection("sensor_dropout", 8, 10)));
  ExpectSafeAndRecovered(run, 8, 18);
  EXPECT_GT(run.out.summary.min_object_clearance, 0.0);
  // The object is predicted through the gap and at its reappearance.
  for (int k = 2; k <= 20; ++k) EXPECT_EQ(run.predicted[k], 1) << "frame " << k;
  std::string predicted;
  for (int n : run.predicted) predicted += std::to_string(n);
  std::printf("[fault loop] objects predicted per frame: %s\n",
              predicted.c_str());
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
  std::string predicted;
  for (int n : run.predicted) predicted += std::to_string(n);
  std::printf("[fault loop] objects predicted per frame: %s\n",
              predicted.c_str());
}

// A 1 m / 0.3 rad odometry spike while the GPS is out (frames 10..29), so
// only the landmarks contradict it.
TEST(FaultLoop, OdometrySpike) {
  const FaultRun run = RunWithFaults(WriteScenario(
      FaultSection("global_pose_loss", 10, 20) +
      FaultSection("odometry_spike",
                   15,
                   1,
                   "  spike_translation: 1.0\n  spike_yaw: 0.3\n")));
  ExpectSafeAndRecovered(run, 10, 30);
  // The spike frame's estimate is pulled off (0.29 m measured); from the
  // next frame on the landmarks hold the online estimate.
  std::string errors;
  for (int k = 14; k < 30; ++k) {
    const StepRecord& step = run.out.record.steps[k];
    ASSERT_TRUE(step.T_world_body_est.has_value());
    const double e =
        std::hypot(step.T_world_body_est->translation().x() - step.gt_ego.x,
                   step.T_world_body_est->translation().y() - step.gt_ego.y);
    if (k != 15) {
      EXPECT_LT(e, 0.05) << "frame " << k;
    }
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), " %d:%.3f", k, e);
    errors += buffer;
  }
  std::printf("[fault loop] odometry spike: online position error (m)%s\n",
              errors.c_str());
}

// The joint solve may take no step for 0.5 s (max_iterations 0: it cannot
// converge): the step rejects every such solve and brakes, saying why.
TEST(FaultLoop, SolverThatDoesNotConverge) {
  const FaultRun run = RunWithFaults(WriteScenario(
      FaultSection("solver_iteration_cap", 15, 5, "  max_iterations: 0\n")));
  ExpectSafeAndRecovered(run, 15, 20);
  for (int k = 15; k < 20; ++k) {
    EXPECT_THAT(run.out.record.steps[k].status,
                HasSubstr("solver made no iteration"))
        << k;
  }
  EXPECT_EQ(run.out.record.steps[14].status, "ok");
  std::printf("[fault loop] frame 15 status: %s; speed at frames 15..20:",
              run.out.record.steps[15].status.c_str());
  for (int k = 15; k <= 20; ++k) {
    std::printf(" %.2f", run.out.record.ground_truth[k].ego_twist.v);
  }
  std::printf(" m/s\n");
  // It decelerated over the fault.
  EXPECT_LT(run.out.record.ground_truth[20].ego_twist.v,
            run.out.record.ground_truth[15].ego_twist.v - 0.3);
}

TEST(FaultLoop, NonFiniteMeasurementBrakesWithAReason) {
  const FaultRun run = RunWithFaults(
      WriteScenario(FaultSection("non_finite_measurement", 15, 1)));
  ExpectSafeAndRecovered(run, 15, 16);
  ASSERT_GT(run.out.record.steps.size(), 16u);
  EXPECT_NE(run.out.record.steps[15].status, "ok");
  EXPECT_THAT(run.out.record.steps[15].status, HasSubstr("finite"));
  std::printf("[fault loop] frame 15 status: %s\n",
              run.out.record.steps[15].status.c_str());
}

}  // namespace
}  // namespace dynojepp
