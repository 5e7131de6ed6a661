#include "dynojepp/eval/metrics.h"

#include <cmath>
#include <map>

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

SE3d Yaw(double rad, const Eigen::Vector3d& t) {
  return SE3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ())), t);
}

TEST(Metrics, RotationAngle) {
  EXPECT_NEAR(
      RotationAngleDeg(Yaw(M_PI / 6, Eigen::Vector3d::Zero())), 30.0, 1e-12);
  EXPECT_NEAR(
      RotationAngleDeg(Yaw(-M_PI / 2, Eigen::Vector3d(1, 2, 3))), 90.0, 1e-12);
  SE3d flipped = Yaw(0.1, Eigen::Vector3d::Zero());
  flipped.rotation().coeffs() *= -1.0;  // same rotation, other hemisphere
  EXPECT_NEAR(RotationAngleDeg(flipped), 0.1 * 180 / M_PI, 1e-12);
}

// An object driving 1 m/frame along x; the estimate of the motion is the truth
// except at one frame, where it is off by 0.3 m along y. E_k = L_k^{-1} H
// L_{k-1} for H = T(0, 0.3) * truth is a 0.3 m translation (in the object
// frame).
TEST(Metrics, MotionErrorByHand) {
  std::map<int64_t, SE3d> gt, est;
  for (int k = 0; k < 5; ++k) {
    // The object also faces +y: the error is rotated into its frame, and its
    // norm is unchanged.
    gt[k] = Yaw(M_PI / 2, Eigen::Vector3d(k, 0, 0));
  }
  for (int k = 1; k < 5; ++k) est[k] = gt[k] * gt[k - 1].inverse();
  est[3] =
      SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0.3, 0)) * est[3];
  const MotionError e = ObjectMotionError(est, gt);
  EXPECT_EQ(e.frames, 4);
  EXPECT_NEAR(e.rmse_t, std::sqrt(0.09 / 4), 1e-12);
  EXPECT_NEAR(e.rmse_r_deg, 0.0, 1e-12);

  // A 2 deg rotation error about the object centre at one frame, for a second
  // object: E = 2 deg, no translation.
  std::map<int64_t, SE3d> gt2, est2;
  for (int k = 0; k < 3; ++k)
    gt2[k] = Yaw(0.1 * k, Eigen::Vector3d(2 * k, 1, 0));
  for (int k = 1; k < 3; ++k) est2[k] = gt2[k] * gt2[k - 1].inverse();
  est2[2] = gt2[2] * Yaw(2 * M_PI / 180, Eigen::Vector3d::Zero()) *
            gt2[2].inverse() * est2[2];
  const MotionError e2 = ObjectMotionError(est2, gt2);
  EXPECT_EQ(e2.frames, 2);
  EXPECT_NEAR(e2.rmse_t, 0.0, 1e-12);
  EXPECT_NEAR(e2.rmse_r_deg, std::sqrt(4.0 / 2), 1e-9);

  const MotionErrorSummary s = MeanMotionError({{1, est}, {2, est2}, {3, {}}},
                                               {{1, gt}, {2, gt2}, {3, gt}});
  EXPECT_EQ(s.per_object.size(), 2u);
  EXPECT_NEAR(s.me_t, 0.5 * std::sqrt(0.09 / 4), 1e-12);
  EXPECT_NEAR(s.me_r_deg, 0.5 * std::sqrt(2.0), 1e-9);
}

// The motion error does not depend on the body-fixed frame of the truth.
TEST(Metrics, MotionErrorIndependentOfObjectFrame) {
  std::map<int64_t, SE3d> gt, gt_offset, est;
  const SE3d offset = Yaw(0.7, Eigen::Vector3d(0.2, -0.4, 0.1));
  for (int k = 0; k < 6; ++k) {
    gt[k] = Yaw(0.2 * k, Eigen::Vector3d(k, 0.1 * k * k, 0));
    gt_offset[k] = gt[k] * offset;
  }
  for (int k = 1; k < 6; ++k) {
    est[k] = Yaw(0.01 * k, Eigen::Vector3d(0.05, 0, 0)) * gt[k] *
             gt[k - 1].inverse();
  }
  const MotionError a = ObjectMotionError(est, gt);
  const MotionError b = ObjectMotionError(est, gt_offset);
  EXPECT_GT(a.rmse_t, 0.01);
  EXPECT_NEAR(a.rmse_r_deg, b.rmse_r_deg, 1e-9);
  // Translation of E_k does depend on the reference point (it is measured at
  // the object's origin), as in DynoSAM; the rotation does not.
}

TEST(Metrics, AteAndRpeByHand) {
  std::map<int64_t, SE3d> gt, est;
  for (int k = 0; k < 4; ++k) {
    gt[k] = Yaw(0.0, Eigen::Vector3d(k, 0, 0));
    est[k] = gt[k];
  }
  // Frame 2 off by 0.4 m in y: ATE = sqrt(0.16 / 4) = 0.2. Relative errors of
  // 0.4 m in the pairs (1,2) and (2,3): RPE_t = sqrt(2 * 0.16 / 3).
  est[2] = Yaw(0.0, Eigen::Vector3d(2, 0.4, 0));
  est[9] = Yaw(0.0, Eigen::Vector3d(100, 0, 0));  // not in gt: ignored
  EXPECT_NEAR(AbsoluteTrajectoryError(est, gt), 0.2, 1e-12);
  const RelativePoseError rpe = OneFrameRelativePoseError(est, gt);
  EXPECT_EQ(rpe.pairs, 3);
  EXPECT_NEAR(rpe.rmse_t, std::sqrt(2 * 0.16 / 3), 1e-12);
  EXPECT_NEAR(rpe.rmse_r_deg, 0.0, 1e-12);
  // A 3 deg yaw error at the last frame: one pair with 3 deg.
  est[2] = gt[2];
  est[3] = Yaw(3 * M_PI / 180, gt[3].translation());
  const RelativePoseError rpe2 = OneFrameRelativePoseError(est, gt);
  EXPECT_NEAR(rpe2.rmse_r_deg, std::sqrt(9.0 / 3), 1e-9);
  EXPECT_NEAR(AbsoluteTrajectoryError(est, gt), 0.0, 1e-12);
}

}  // namespace
}  // namespace dynojepp
