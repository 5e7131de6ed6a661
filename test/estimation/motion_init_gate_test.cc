// EstimatorOptions::max_motion_init_rotation: a new object motion starts
// from the constant-velocity prediction unless the alignment of the
// object's known points turns less than the gate away from it. With a few
// noisy points (a small object far away) the alignment often fits the noise
// with a motion turned by tens of degrees, and the solve keeps that local
// minimum; with the gate the estimate stays near the truth.
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "Eigen/Geometry"
#include "dynojepp/estimation/estimator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// The rotation angle (rad) of H_0^{-1} H_1 of object 0 after three frames:
// the robot still, 40 static points around, one small object (three points
// 0.12 m apart, like the recorded failure) 8 m ahead moving sideways at
// 0.5 m/s without turning; points with depth-dominated noise. The truth is
// 0.
double SolvedTurn(uint32_t seed, double gate) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  EstimatorOptions options;
  options.window_size = 5;
  options.max_motion_init_rotation = gate;
  Estimator est(options);
  const SE3d T_camera_body = DefaultTBodyCamera().inverse();
  std::vector<Eigen::Vector3d> statics;
  for (int i = 0; i < 40; ++i) {
    statics.emplace_back(
        4.0 + 4.0 * (uniform(rng) + 1.0), 4.0 * uniform(rng), uniform(rng));
  }
  const std::vector<Eigen::Vector3d> shape = {
      {0.0, 0.0, 0.0}, {0.12, 0.0, 0.05}, {0.0, 0.1, 0.12}};
  const double sigma_xy = 0.02, sigma_z = 0.08;  // camera frame, z = depth
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  covariance.diagonal() << sigma_xy * sigma_xy, sigma_xy * sigma_xy,
      sigma_z * sigma_z;
  auto measure = [&](const Eigen::Vector3d& p_body) {
    Eigen::Vector3d c = T_camera_body * p_body;
    c += Eigen::Vector3d(
        sigma_xy * normal(rng), sigma_xy * normal(rng), sigma_z * normal(rng));
    return c;
  };
  for (int k = 0; k < 3; ++k) {
    FrameInput in;
    in.frame = k;
    if (k > 0) in.odometry = OdometryMeasurement();  // identity motion
    for (size_t i = 0; i < statics.size(); ++i) {
      PointObservation p;
      p.track_id = static_cast<int64_t>(i);
      p.p_camera = measure(statics[i]);
      p.covariance = covariance;
      in.points.push_back(p);
    }
    const Eigen::Vector3d centre(8.0, -0.5 + 0.05 * k, 0.2);
    for (size_t i = 0; i < shape.size(); ++i) {
      PointObservation p;
      p.track_id = 100 + static_cast<int64_t>(i);
      p.object_id = 0;
      p.p_camera = measure(centre + shape[i]);
      p.covariance = covariance;
      in.points.push_back(p);
    }
    const Status s = est.AddFrame(in);
    EXPECT_TRUE(s.ok()) << s.message();
  }
  const Result<SE3d> H0 = est.Motion(0, 0), H1 = est.Motion(0, 1);
  EXPECT_TRUE(H0.ok() && H1.ok());
  if (!H0.ok() || !H1.ok()) return M_PI;
  return Eigen::AngleAxisd((H0->inverse() * *H1).rotation()).angle();
}

TEST(MotionInitGate, KeepsFewPointObjectsFromFlipping) {
  const double gate = EstimatorOptions().max_motion_init_rotation;
  ASSERT_GT(gate, 0.0);
  constexpr int kTrials = 100;
  int flipped_free = 0, flipped_gated = 0;
  double mean_free = 0.0, mean_gated = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const double free = SolvedTurn(1000 + t, 0.0);
    const double gated = SolvedTurn(1000 + t, gate);
    flipped_free += free > M_PI / 2;  // 90 deg
    flipped_gated += gated > M_PI / 2;
    mean_free += free / kTrials;
    mean_gated += gated / kTrials;
  }
  std::cout << "object turned > 90 deg in " << flipped_free << "/" << kTrials
            << " trials without the gate, " << flipped_gated
            << " with it; mean turn " << mean_free * 180.0 / M_PI << " / "
            << mean_gated * 180.0 / M_PI << " deg\n";
  // Measured: 23/100 flipped without the gate, 9/100 with it (the solve
  // itself still finds the flipped minimum from the prediction in those:
  // three points with 8 cm of depth noise 12 cm apart hardly fix the
  // rotation; the gate mends the initialisation, not the observability);
  // mean turn 53 / 32 deg.
  EXPECT_GT(flipped_free, 10);
  EXPECT_LT(2 * flipped_gated, flipped_free);
  EXPECT_LT(mean_gated, 0.75 * mean_free);
}

TEST(MotionInitGate, RefusesANonFiniteGate) {
  EstimatorOptions options;
  options.max_motion_init_rotation = std::nan("");
  EXPECT_FALSE(Estimator::ValidateOptions(options).ok());
  options.max_motion_init_rotation = 0.0;  // no gate
  EXPECT_TRUE(Estimator::ValidateOptions(options).ok());
}

}  // namespace
}  // namespace dynojepp
