// Bad input to DynoJeppSystem on a small synthetic map (fast; the recorded
// closed-loop cases are in dynojepp_system_test.cc's FailedSolveBrakes):
// every failure is a braking (or, for a non-finite velocity, zero) command
// with a reason, all numbers finite, and the system keeps working with the
// next good frame.
#include <cmath>
#include <limits>

#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/pipeline/dynojepp_system.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class PipelineBadInput : public ::testing::Test {
 protected:
  PipelineBadInput() : grid_(MakeEmptyGrid(8.0, 6.0)), esdf_(grid_) {
    config_.mpc.horizon = 10;
    // Start at (1, 3), heading +x, in free space.
    config_.estimator.initial_pose =
        SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 3.0, 0.0));
  }

  // A frame with odometry (after the first) and no points: the estimator
  // follows the odometry.
  StepInput Frame(int64_t k) const {
    StepInput in;
    in.frame.frame = k;
    if (k > first_) {
      in.frame.odometry = OdometryMeasurement();
    }
    in.frame.global_pose = GlobalPoseMeasurement();
    in.frame.global_pose->p_world = Eigen::Vector3d(1.0, 3.0, 0.0);
    in.frame.global_pose->position_covariance =
        1e-4 * Eigen::Matrix3d::Identity();
    in.velocity = Eigen::Vector2d(0.2, 0.0);
    return in;
  }

  void ExpectBrakes(const StepResult& r,
                    const StepInput& in,
                    const std::string& reason) {
    EXPECT_FALSE(r.ok);
    EXPECT_THAT(r.reason, HasSubstr(reason));
    EXPECT_TRUE(r.acceleration.allFinite());
    EXPECT_TRUE(r.velocity.allFinite());
    EXPECT_TRUE(
        r.acceleration.isApprox(BrakingAcceleration(config_.mpc, in.velocity)))
        << r.acceleration.transpose();
  }

  OccupancyGrid grid_;
  Esdf esdf_;
  DynoJeppConfig config_;
  int64_t first_ = 0;
};

TEST_F(PipelineBadInput, GoalsThatAreNotFiniteOrOutsideTheMapAreRefused) {
  DynoJeppSystem system(config_, &esdf_);
  const Eigen::Vector2d start(1.0, 3.0);
  EXPECT_THAT(system.SetGoal(start, {6.0, 3.0, kNaN}).message(),
              HasSubstr("goal: not finite"));
  EXPECT_THAT(system.SetGoal(start, {kNaN, 3.0, 0.0}).message(),
              HasSubstr("not finite"));
  EXPECT_THAT(system.SetGoal({kNaN, 3.0}, {6.0, 3.0, 0.0}).message(),
              HasSubstr("not finite"));
  EXPECT_THAT(system.SetGoal(start, {60.0, 3.0, 0.0}).message(),
              HasSubstr("outside the map"));
  EXPECT_THAT(system.SetGoal({-1e300, 3.0}, {6.0, 3.0, 0.0}).message(),
              HasSubstr("outside the map"));
  // Steps after a refused goal brake and say why.
  const StepInput in = Frame(0);
  ExpectBrakes(system.Step(in), in, "no global path");
}

TEST_F(PipelineBadInput, StepWithoutAGoalBrakes) {
  DynoJeppSystem system(config_, &esdf_);
  const StepInput in = Frame(0);
  ExpectBrakes(system.Step(in), in, "no goal set");
}

TEST_F(PipelineBadInput, BadFramesBrakeAndTheNextGoodFrameRecovers) {
  DynoJeppSystem system(config_, &esdf_);
  ASSERT_TRUE(system.SetGoal({1.0, 3.0}, {6.0, 3.0, 0.0}).ok());
  const StepResult r0 = system.Step(Frame(0));
  ASSERT_TRUE(r0.ok) << r0.reason;

  StepInput repeated = Frame(0);  // out of order
  ExpectBrakes(system.Step(repeated), repeated, "frame: 0 is not after");

  StepInput no_odometry = Frame(1);
  no_odometry.frame.odometry.reset();
  ExpectBrakes(system.Step(no_odometry), no_odometry, "odometry: required");

  StepInput inf_gps = Frame(1);
  inf_gps.frame.global_pose->p_world.x() =
      std::numeric_limits<double>::infinity();
  ExpectBrakes(system.Step(inf_gps), inf_gps, "global_pose.p_world");

  // Finite but huge (beyond Estimator::kMaxMeasurementValue): the
  // estimator's validation refuses it, and the step brakes.
  StepInput huge_gps = Frame(1);
  huge_gps.frame.global_pose->p_world.y() = 1e300;
  ExpectBrakes(system.Step(huge_gps),
               huge_gps,
               "estimation: global_pose.p_world: beyond the bound |value| <= "
               "1e6");
  StepInput huge_point = Frame(1);
  PointObservation point;
  point.track_id = 7;
  point.p_camera = Eigen::Vector3d(0.1, 0.2, 1e300);
  point.covariance = 1e-4 * Eigen::Matrix3d::Identity();
  huge_point.frame.points.push_back(point);
  ExpectBrakes(
      system.Step(huge_point), huge_point, "estimation: points[0].p_camera");
  StepInput huge_odometry = Frame(1);
  huge_odometry.frame.odometry->T_prev_curr =
      SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-2e6, 0.0, 0.0));
  ExpectBrakes(system.Step(huge_odometry),
               huge_odometry,
               "estimation: odometry.T_prev_curr");

  StepInput nan_velocity = Frame(1);
  nan_velocity.velocity[1] = kNaN;
  const StepResult rv = system.Step(nan_velocity);
  EXPECT_FALSE(rv.ok);
  EXPECT_TRUE(rv.acceleration.isZero());

  // None of these entered the estimator: frame 1 is still free, and good.
  const StepResult r1 = system.Step(Frame(1));
  EXPECT_TRUE(r1.ok) << r1.reason;
  EXPECT_EQ(system.estimator().Frames().size(), 2u);
  EXPECT_TRUE(r1.acceleration.allFinite());
}

}  // namespace
}  // namespace dynojepp
