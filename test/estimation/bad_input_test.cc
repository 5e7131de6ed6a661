// Bad and degenerate input to the Estimator beyond estimator_test.cc's
// BadInputIsRejectedAndLeavesTheStateUnchanged (NaN/Inf, bad covariances,
// reused tracks, out-of-order frames, unknown query ids): empty frames,
// gaps in the frame ids, degenerate points and huge values, an object that
// reappears after leaving the window. Each either is rejected with a Status
// naming the field or has the documented result, checked against an
// independent reference (composed odometry).
#include <cmath>
#include <limits>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

SE3d Step(double dx, double yaw) {
  return SE3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(dx, 0.0, 0.0));
}

FrameInput Frame(int64_t k, const SE3d& odometry, bool first = false) {
  FrameInput in;
  in.frame = k;
  if (!first) {
    in.odometry = OdometryMeasurement();
    in.odometry->T_prev_curr = odometry;
  }
  return in;
}

double PoseError(const SE3d& a, const SE3d& b) {
  return (a.inverse() * b).Log().norm();
}

// Frames without any point or global pose: accepted, and (with nothing
// else to fuse) the pose is exactly the composed odometry, also after the
// window slides and marginalises.
TEST(EstimatorBadInput, EmptyFramesFollowTheOdometry) {
  EstimatorOptions options;
  options.window_size = 3;
  Estimator est(options);
  ASSERT_TRUE(est.AddFrame(Frame(0, SE3d(), true)).ok());
  SE3d truth = options.initial_pose;
  for (int64_t k = 1; k <= 8; ++k) {
    const SE3d odo = Step(0.1 * k, 0.05);
    truth = truth * odo;
    const Status s = est.AddFrame(Frame(k, odo));
    ASSERT_TRUE(s.ok()) << s.message();
    const Result<SE3d> pose = est.Pose(k);
    ASSERT_TRUE(pose.ok()) << pose.message();
    EXPECT_LT(PoseError(*pose, truth), 1e-6) << "frame " << k;
  }
  EXPECT_EQ(est.WindowFrames().size(), 3u);
}

// Frame ids only have to increase: a gap (a dropped frame) is accepted and
// the odometry is taken as the motion between the two frames given.
TEST(EstimatorBadInput, GapsInFrameIdsAreAcceptedAndBackwardsIsNot) {
  Estimator est;
  ASSERT_TRUE(est.AddFrame(Frame(10, SE3d(), true)).ok());
  const SE3d odo = Step(0.5, 0.1);
  ASSERT_TRUE(est.AddFrame(Frame(17, odo)).ok());
  EXPECT_LT(PoseError(*est.Pose(17), EstimatorOptions().initial_pose * odo),
            1e-6);
  EXPECT_FALSE(est.Pose(12).ok());  // never given
  EXPECT_THAT(est.AddFrame(Frame(16, odo)).message(),
              HasSubstr("frame: 16 is not after the last frame 17"));
  EXPECT_THAT(est.AddFrame(Frame(-1, odo)).message(),
              HasSubstr("frame: -1 is not after the last frame 17"));
}

// A point at the camera centre or behind it is a valid 3D observation for
// the estimator (it is not a projection): accepted, estimates stay finite.
TEST(EstimatorBadInput, DegeneratePointsKeepEstimatesFinite) {
  Estimator est;
  FrameInput f0 = Frame(0, SE3d(), true);
  for (int i = 0; i < 3; ++i) {
    PointObservation p;
    p.track_id = i;
    p.p_camera = Eigen::Vector3d(0.0, 0.0, i == 0 ? 0.0 : -1.0 - i);
    f0.points.push_back(p);
  }
  ASSERT_TRUE(est.AddFrame(f0).ok());
  FrameInput f1 = Frame(1, Step(0.1, 0.0));
  f1.points = f0.points;
  ASSERT_TRUE(est.AddFrame(f1).ok());
  for (int64_t k : {0, 1}) {
    const Result<SE3d> pose = est.Pose(k);
    ASSERT_TRUE(pose.ok());
    EXPECT_TRUE(pose->translation().allFinite());
    EXPECT_TRUE(pose->rotation().coeffs().allFinite());
  }
  for (int i = 0; i < 3; ++i) {
    const Result<Eigen::Vector3d> point = est.StaticPoint(i);
    ASSERT_TRUE(point.ok()) << point.message();
    EXPECT_TRUE(point->allFinite());
  }
}

// Huge but finite numbers (beyond Estimator::kMaxMeasurementValue = 1e6)
// are rejected with the field named, and the estimator is left unchanged;
// values at the bound are accepted and give finite estimates.
TEST(EstimatorBadInput, HugeFiniteValuesAreRejectedNamingTheField) {
  const double kMax = std::numeric_limits<double>::max();
  for (double huge : {2e6, 1e150, 1e300, kMax, -1e300}) {
    SCOPED_TRACE(huge);
    Estimator est;
    FrameInput f0 = Frame(0, SE3d(), true);
    PointObservation p;
    p.track_id = 1;
    p.p_camera = Eigen::Vector3d(1.0, 0.0, 1.0);
    PointObservation q = p;
    q.track_id = 2;
    q.p_camera = Eigen::Vector3d(huge, 0.0, 1.0);
    f0.points = {p, q};
    EXPECT_THAT(est.AddFrame(f0).message(),
                HasSubstr("points[1].p_camera: beyond the bound"));
    EXPECT_TRUE(est.Frames().empty());

    f0.points = {p};
    ASSERT_TRUE(est.AddFrame(f0).ok());
    FrameInput f1 = Frame(1, Step(huge, 0.0));
    EXPECT_THAT(
        est.AddFrame(f1).message(),
        HasSubstr("odometry.T_prev_curr.translation: beyond the bound"));
    f1 = Frame(1, Step(0.1, 0.0));
    f1.global_pose = GlobalPoseMeasurement();
    f1.global_pose->p_world = Eigen::Vector3d(0.0, huge, 0.0);
    EXPECT_THAT(est.AddFrame(f1).message(),
                HasSubstr("global_pose.p_world: beyond the bound"));
    f1.global_pose->p_world.setZero();
    f1.global_pose->has_yaw = true;
    f1.global_pose->yaw = huge;
    EXPECT_THAT(est.AddFrame(f1).message(),
                HasSubstr("global_pose.yaw: beyond the bound"));
    EXPECT_EQ(est.Frames().size(), 1u);  // none of the bad frames went in
  }
  // At the bound: accepted, finite estimates.
  Estimator est;
  FrameInput f0 = Frame(0, SE3d(), true);
  PointObservation p;
  p.track_id = 1;
  p.p_camera = Eigen::Vector3d(Estimator::kMaxMeasurementValue, 0.0, 1.0);
  f0.points = {p};
  const Status s = est.AddFrame(f0);
  ASSERT_TRUE(s.ok()) << s.message();
  const Result<SE3d> pose = est.Pose(0);
  ASSERT_TRUE(pose.ok());
  EXPECT_TRUE(pose->translation().allFinite());
  EXPECT_TRUE(pose->rotation().coeffs().allFinite());
}

// An object that leaves the window and comes back with the same id gets a
// new keyframe: queries of the frames in between are errors, not garbage.
TEST(EstimatorBadInput, ObjectReappearingAfterTheWindowIsReinitialised) {
  EstimatorOptions options;
  options.window_size = 3;
  Estimator est(options);
  auto object_points = [](int64_t k, double x) {
    std::vector<PointObservation> points;
    for (int i = 0; i < 4; ++i) {
      PointObservation p;
      p.track_id = 100 + i;
      p.object_id = 7;
      p.p_camera = Eigen::Vector3d(0.2 * (i % 2) + x, 0.2 * (i / 2), 4.0);
      points.push_back(p);
    }
    return points;
  };
  auto static_points = [](int64_t k) {
    std::vector<PointObservation> points;
    for (int i = 0; i < 6; ++i) {
      PointObservation p;
      p.track_id = i;
      p.p_camera = Eigen::Vector3d(i - 2.5, 0.3 * i - 1.0, 5.0 + i - 0.1 * k);
      points.push_back(p);
    }
    return points;
  };
  const SE3d odo(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.1));
  for (int64_t k = 0; k <= 9; ++k) {
    FrameInput in = Frame(k, odo, k == 0);
    in.points = static_points(k);
    if (k <= 2 || k >= 8) {
      for (const PointObservation& p : object_points(k, 0.05 * k)) {
        in.points.push_back(p);
      }
    }
    const Status s = est.AddFrame(in);
    ASSERT_TRUE(s.ok()) << "frame " << k << ": " << s.message();
  }
  EXPECT_FALSE(est.Motion(7, 5).ok());  // not seen at 5
  const Result<SE3d> pose = est.ObjectPose(7, 9);
  ASSERT_TRUE(pose.ok()) << pose.message();
  EXPECT_TRUE(pose->translation().allFinite());
}

// The split API called out of turn.
TEST(EstimatorBadInput, FinishFrameWithoutMeasurementsIsHarmless) {
  Estimator est;
  EXPECT_TRUE(est.FinishFrame().ok());
  EXPECT_TRUE(est.Frames().empty());
  ASSERT_TRUE(est.AddFrame(Frame(0, SE3d(), true)).ok());
  EXPECT_TRUE(est.FinishFrame().ok());
  EXPECT_EQ(est.Frames().size(), 1u);
}

}  // namespace
}  // namespace dynojepp
