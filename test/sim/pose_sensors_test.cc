#include "dynojepp/sim/pose_sensors.h"

#include <cmath>
#include <random>

#include "dynojepp/geometry/se2.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace sim {
namespace {

TEST(PoseSensorsTest, OdometryNoiseHasTheStatedSigmas) {
  std::mt19937 rng(17);
  const SE3d prev = FromPlanar(1.0, 2.0, 0.4);
  const SE3d curr = FromPlanar(1.08, 2.03, 0.45);
  const SE3d truth = prev.inverse() * curr;
  const int n = 20000;
  Vector6d sum = Vector6d::Zero();
  Vector6d sum_sq = Vector6d::Zero();
  for (int i = 0; i < n; ++i) {
    const OdometryMeasurement m =
        MeasureOdometry(prev, curr, 0.01, 0.005, &rng);
    const Vector6d e = (truth.inverse() * m.T_prev_curr).Log();
    sum += e;
    sum_sq += e.cwiseProduct(e);
  }
  for (int i = 0; i < 6; ++i) {
    const double sigma = i < 3 ? 0.01 : 0.005;
    const double mean = sum[i] / n;
    EXPECT_NEAR(mean, 0.0, 4 * sigma / std::sqrt(n)) << i;
    EXPECT_NEAR(std::sqrt(sum_sq[i] / n - mean * mean), sigma, 0.02 * sigma)
        << i;
  }
  // Noise free when the sigmas are zero.
  const OdometryMeasurement exact = MeasureOdometry(prev, curr, 0.0, 0.0, &rng);
  EXPECT_LT((truth.inverse() * exact.T_prev_curr).Log().norm(), 1e-14);
}

TEST(PoseSensorsTest, GlobalPoseNoiseAndRate) {
  std::mt19937 rng(19);
  const SE3d pose = FromPlanar(5.0, 6.0, 3.1);
  const int n = 20000;
  double sum_x = 0, sum_xx = 0, sum_yaw = 0, sum_yy = 0;
  for (int i = 0; i < n; ++i) {
    const GlobalPoseMeasurement m = MeasureGlobalPose(pose, 0.1, 0.02, &rng);
    const double ex = m.p_world.x() - 5.0;
    const double ey = WrapAngle(m.yaw - 3.1);  // wraps across +-pi
    sum_x += ex;
    sum_xx += ex * ex;
    sum_yaw += ey;
    sum_yy += ey * ey;
  }
  EXPECT_NEAR(sum_x / n, 0.0, 4 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum_xx / n), 0.1, 0.002);
  EXPECT_NEAR(sum_yaw / n, 0.0, 4 * 0.02 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum_yy / n), 0.02, 0.0004);
  // 2 Hz at dt = 0.1: every 5th frame from k = 0; 0 Hz: never.
  int count = 0;
  for (int k = 0; k < 100; ++k) {
    if (HasGlobalPose(k, 0.1, 2.0)) {
      EXPECT_EQ(k % 5, 0);
      ++count;
    }
    EXPECT_FALSE(HasGlobalPose(k, 0.1, 0.0));
    EXPECT_TRUE(HasGlobalPose(k, 0.1, 10.0));
    EXPECT_TRUE(HasGlobalPose(k, 0.1, 50.0));  // faster than the frames
  }
  EXPECT_EQ(count, 20);
  EXPECT_TRUE(HasGlobalPose(50, 0.1, 0.2));
  EXPECT_FALSE(HasGlobalPose(49, 0.1, 0.2));
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp
