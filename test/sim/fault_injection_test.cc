#include "dynojepp/sim/fault_injection.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "dynojepp/sim/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace sim {
namespace {

using ::testing::HasSubstr;

// A frame with three static points, two points of object 1 and one of
// object 2, odometry and a global pose.
Frame MakeFrame(int k) {
  Frame f;
  f.k = k;
  for (int i = 0; i < 3; ++i) {
    f.static_points.push_back({i, Eigen::Vector3d(0.1 * i, 0.2, 2.0 + i)});
  }
  f.object_points.push_back({1, 10, Eigen::Vector3d(0.0, 0.0, 3.0)});
  f.object_points.push_back({1, 11, Eigen::Vector3d(0.1, 0.0, 3.0)});
  f.object_points.push_back({2, 20, Eigen::Vector3d(-1.0, 0.0, 4.0)});
  OdometryMeasurement odo;
  odo.T_prev_curr =
      SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
           Eigen::Vector3d(0.1, 0.01, 0.0));
  odo.sigma_translation = 0.01;
  odo.sigma_rotation = 0.005;
  f.odometry = odo;
  GlobalPoseMeasurement gps;
  gps.p_world = Eigen::Vector3d(1.0, 2.0, 0.0);
  f.global_pose = gps;
  return f;
}

FaultSpec Fault(FaultKind kind, int first, int frames) {
  FaultSpec f;
  f.kind = kind;
  f.first_frame = first;
  f.num_frames = frames;
  return f;
}

TEST(FaultInjection, KindNamesRoundTrip) {
  for (FaultKind kind : AllFaultKinds()) {
    ASSERT_TRUE(ParseFaultKind(FaultKindName(kind)).has_value());
    EXPECT_EQ(*ParseFaultKind(FaultKindName(kind)), kind);
  }
  EXPECT_FALSE(ParseFaultKind("gremlins").has_value());
  EXPECT_EQ(DescribeFault(Fault(FaultKind::kSensorDropout, 20, 10)),
            "sensor_dropout@20+10");
}

TEST(FaultInjection, ActiveOnlyInsideTheInterval) {
  const std::vector<FaultSpec> faults = {
      Fault(FaultKind::kSensorDropout, 5, 3)};
  for (int k : {0, 4, 8, 9}) {
    const Frame f = ApplyFaults(MakeFrame(k), faults);
    EXPECT_EQ(f.static_points.size(), 3u) << k;
    EXPECT_EQ(f.object_points.size(), 3u) << k;
  }
  for (int k : {5, 6, 7}) {
    const Frame f = ApplyFaults(MakeFrame(k), faults);
    EXPECT_TRUE(f.static_points.empty()) << k;
    EXPECT_TRUE(f.object_points.empty()) << k;
    // Dropout is the camera only.
    EXPECT_TRUE(f.odometry.has_value());
    EXPECT_TRUE(f.global_pose.has_value());
  }
  EXPECT_EQ(ActiveFaults(faults, 4).size(), 0u);
  EXPECT_EQ(ActiveFaults(faults, 7).size(), 1u);
}

TEST(FaultInjection, GlobalPoseLossRemovesOnlyTheGlobalPose) {
  const Frame f =
      ApplyFaults(MakeFrame(3), {Fault(FaultKind::kGlobalPoseLoss, 0, 10)});
  EXPECT_FALSE(f.global_pose.has_value());
  EXPECT_TRUE(f.odometry.has_value());
  EXPECT_EQ(f.static_points.size(), 3u);
}

TEST(FaultInjection, OcclusionRemovesOneObjectOrAll) {
  FaultSpec one = Fault(FaultKind::kObjectOcclusion, 0, 10);
  one.object_id = 1;
  Frame f = ApplyFaults(MakeFrame(2), {one});
  ASSERT_EQ(f.object_points.size(), 1u);
  EXPECT_EQ(f.object_points[0].object_id, 2);
  EXPECT_EQ(f.static_points.size(), 3u);
  FaultSpec all = Fault(FaultKind::kObjectOcclusion, 0, 10);
  f = ApplyFaults(MakeFrame(2), {all});
  EXPECT_TRUE(f.object_points.empty());
  EXPECT_EQ(f.static_points.size(), 3u);
}

TEST(FaultInjection, OdometrySpikeAddsAWrongIncrementInTheBodyFrame) {
  FaultSpec spike = Fault(FaultKind::kOdometrySpike, 2, 1);
  spike.spike_translation = 1.5;
  spike.spike_yaw = 0.4;
  const Frame clean = MakeFrame(2);
  const Frame f = ApplyFaults(clean, {spike});
  ASSERT_TRUE(f.odometry.has_value());
  // Independent reference: a planar move of 1.5 m along the arc of a 0.4
  // rad turn (SE(3) exp with rho = (1.5, 0, 0), phi = (0, 0, 0.4)): the
  // chord of length 2 (1.5 / 0.4) sin(0.2) at angle 0.2 in the body frame.
  const double chord = 2.0 * (1.5 / 0.4) * std::sin(0.2);
  const Eigen::Vector3d local(chord * std::cos(0.2), chord * std::sin(0.2), 0);
  const Eigen::Vector3d expected =
      clean.odometry->T_prev_curr.translation() +
      clean.odometry->T_prev_curr.rotation() * local;
  EXPECT_LT((f.odometry->T_prev_curr.translation() - expected).norm(), 1e-12);
  const double yaw_clean = std::atan2(
      clean.odometry->T_prev_curr.rotation().toRotationMatrix()(1, 0),
      clean.odometry->T_prev_curr.rotation().toRotationMatrix()(0, 0));
  const double yaw =
      std::atan2(f.odometry->T_prev_curr.rotation().toRotationMatrix()(1, 0),
                 f.odometry->T_prev_curr.rotation().toRotationMatrix()(0, 0));
  EXPECT_NEAR(yaw - yaw_clean, 0.4, 1e-12);
  EXPECT_EQ(f.odometry->sigma_translation, clean.odometry->sigma_translation);
  // Only frame 2.
  EXPECT_LT(
      (ApplyFaults(MakeFrame(3), {spike}).odometry->T_prev_curr.translation() -
       clean.odometry->T_prev_curr.translation())
          .norm(),
      1e-15);
}

TEST(FaultInjection, NonFiniteMeasurementCorruptsOdometryAndAPoint) {
  const Frame f = ApplyFaults(MakeFrame(4),
                              {Fault(FaultKind::kNonFiniteMeasurement, 4, 1)});
  ASSERT_TRUE(f.odometry.has_value());
  EXPECT_FALSE(f.odometry->T_prev_curr.translation().allFinite());
  EXPECT_FALSE(f.static_points[0].p_camera.allFinite());
  EXPECT_TRUE(f.static_points[1].p_camera.allFinite());
}

TEST(FaultInjection, SolverLimitIsTheSmallestActiveCap) {
  FaultSpec a = Fault(FaultKind::kSolverIterationCap, 10, 10);
  a.max_iterations = 3;
  FaultSpec b = Fault(FaultKind::kSolverIterationCap, 15, 10);
  b.max_iterations = 1;
  EXPECT_EQ(SolverIterationLimitAt({a, b}, 9), -1);
  EXPECT_EQ(SolverIterationLimitAt({a, b}, 12), 3);
  EXPECT_EQ(SolverIterationLimitAt({a, b}, 17), 1);
  EXPECT_EQ(SolverIterationLimitAt({a, b}, 22), 1);
  EXPECT_EQ(SolverIterationLimitAt({a, b}, 25), -1);
  FaultSpec none = Fault(FaultKind::kSolverIterationCap, 30, 1);
  EXPECT_EQ(none.max_iterations, 0);  // the default: no step at all
  EXPECT_EQ(SolverIterationLimitAt({a, none}, 30), 0);
  // The cap does not change frames.
  const Frame f = ApplyFaults(MakeFrame(12), {a});
  EXPECT_EQ(f.static_points.size(), 3u);
}

// Records what the wrapped controller was given.
class SpyController : public ReportingController {
 public:
  EgoCommand Compute(const Frame& frame) override {
    frames.push_back(frame);
    telemetry_.status = "ok";
    return EgoCommand::Velocity(0.5, 0.0);
  }
  const StepTelemetry& telemetry() const override { return telemetry_; }
  bool SetSolverIterationLimit(int max_iterations) override {
    limits.push_back(max_iterations);
    return true;
  }
  std::vector<Frame> frames;
  std::vector<int> limits;

 private:
  StepTelemetry telemetry_;
};

TEST(FaultInjection, ControllerAppliesFaultsSetsLimitsAndReportsThem) {
  auto spy = std::make_unique<SpyController>();
  SpyController* s = spy.get();
  FaultSpec cap = Fault(FaultKind::kSolverIterationCap, 2, 2);
  cap.max_iterations = 1;
  FaultInjectingController c(std::move(spy),
                             {Fault(FaultKind::kSensorDropout, 1, 2), cap});
  std::vector<std::string> reported;
  for (int k = 0; k < 6; ++k) {
    const EgoCommand cmd = c.Compute(MakeFrame(k));
    EXPECT_EQ(cmd.linear, 0.5);
    reported.push_back(c.telemetry().faults);
    EXPECT_EQ(c.telemetry().status, "ok");
  }
  ASSERT_EQ(s->frames.size(), 6u);
  EXPECT_EQ(s->frames[0].static_points.size(), 3u);
  EXPECT_TRUE(s->frames[1].static_points.empty());
  EXPECT_TRUE(s->frames[2].static_points.empty());
  EXPECT_EQ(s->frames[3].static_points.size(), 3u);
  // Set at frame 2, restored at frame 4, not repeated in between.
  EXPECT_EQ(s->limits, (std::vector<int>{1, -1}));
  EXPECT_EQ(reported[0], "");
  EXPECT_EQ(reported[1], "sensor_dropout@1+2");
  EXPECT_EQ(reported[2], "sensor_dropout@1+2,solver_iteration_cap@2+2");
  EXPECT_EQ(reported[4], "");
}

std::string ScenarioText(const std::string& faults) {
  return "map: ../maps/warehouse.yaml\nseed: 1\nmax_steps: 10\n"
         "ego_start: 3 13.6 0\nego_goal: 6 13.6 0\n"
         "object:\n  id: 4\n  behaviour: path\n  radius: 0.3\n  speed: 0.5\n"
         "  waypoints: 9 13.6, 12 13.6\n" +
         faults;
}

TEST(FaultInjection, ScenarioFaultSections) {
  const Scenario s = ParseScenario(
      ScenarioText("fault:\n  kind: object_occlusion\n  first_frame: 5\n"
                   "  frames: 20\n  object: 4\n"
                   "fault:\n  kind: odometry_spike\n  first_frame: 7\n"
                   "  frames: 1\n  spike_translation: 0.8\n  spike_yaw: 0.2\n"
                   "fault:\n  kind: solver_iteration_cap\n  first_frame: 0\n"
                   "  frames: 3\n  max_iterations: 2\n"),
      "/x/s.yaml");
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[0].kind, FaultKind::kObjectOcclusion);
  EXPECT_EQ(s.faults[0].first_frame, 5);
  EXPECT_EQ(s.faults[0].num_frames, 20);
  EXPECT_EQ(s.faults[0].object_id, 4);
  EXPECT_EQ(s.faults[1].kind, FaultKind::kOdometrySpike);
  EXPECT_DOUBLE_EQ(s.faults[1].spike_translation, 0.8);
  EXPECT_DOUBLE_EQ(s.faults[1].spike_yaw, 0.2);
  EXPECT_EQ(s.faults[2].max_iterations, 2);
  EXPECT_EQ(s.fault_lines[0], 12);
  EXPECT_EQ(s.config.objects.size(), 1u);
  // Without fault sections: none.
  EXPECT_TRUE(ParseScenario(ScenarioText(""), "/x/s.yaml").faults.empty());
}

TEST(FaultInjection, ScenarioFaultErrorsNameLineAndField) {
  const auto error = [](const std::string& faults) {
    try {
      ParseScenario(ScenarioText(faults), "/x/s.yaml");
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(
      error("fault:\n  kind: gremlins\n  first_frame: 1\n  frames: 1\n"),
      HasSubstr("/x/s.yaml:13: kind: unknown fault kind 'gremlins'"));
  EXPECT_THAT(error("fault:\n  kind: sensor_dropout\n  first_frame: 1\n"),
              HasSubstr("/x/s.yaml:12: fault: missing field 'frames'"));
  EXPECT_THAT(
      error("fault:\n  kind: sensor_dropout\n  first_frame: 1\n  frames: 0\n"),
      HasSubstr("/x/s.yaml:15: frames: must be >= 1"));
  EXPECT_THAT(error("fault:\n  kind: object_occlusion\n  first_frame: 1\n"
                    "  frames: 2\n  object: 9\n"),
              HasSubstr("/x/s.yaml:12: fault: object: no object with id 9"));
  EXPECT_THAT(error("fault:\n  kind: sensor_dropout\n  first_frame: 1\n"
                    "  frames: 2\n  colour: red\n"),
              HasSubstr("/x/s.yaml:16: colour: unknown key in fault"));
  EXPECT_THAT(error("fault: now\n"),
              HasSubstr("a section header takes no value"));
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp
