#include "dynojepp/pipeline/sim_controller.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

OdometryMeasurement Odometry(const Vector6d& xi, const Vector6d& sigma) {
  OdometryMeasurement m;
  m.T_prev_curr = SE3d::Exp(xi);
  m.covariance = sigma.cwiseAbs2().asDiagonal();
  return m;
}

// The composed covariance against a Monte Carlo reference: sample the
// right perturbations of both motions and measure the perturbation of the
// product.
TEST(OdometryChainTest, ComposedCovarianceMatchesSampling) {
  Vector6d xa, xb, sa, sb;
  xa << 0.3, 0.1, 0.0, 0.0, 0.0, 0.4;
  xb << 0.2, -0.2, 0.05, 0.1, -0.05, -0.3;
  sa << 0.01, 0.02, 0.005, 0.004, 0.003, 0.01;
  sb << 0.02, 0.01, 0.01, 0.002, 0.006, 0.005;
  const OdometryMeasurement a = Odometry(xa, sa), b = Odometry(xb, sb);
  const OdometryMeasurement ab = ComposeOdometry(a, b);
  EXPECT_LT((ab.T_prev_curr.translation() -
             (a.T_prev_curr * b.T_prev_curr).translation())
                .norm(),
            1e-12);

  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const int samples = 40000;
  Matrix6d cov = Matrix6d::Zero();
  const SE3d inv = ab.T_prev_curr.inverse();
  for (int s = 0; s < samples; ++s) {
    Vector6d da, db;
    for (int i = 0; i < 6; ++i) {
      da[i] = sa[i] * n(rng);
      db[i] = sb[i] * n(rng);
    }
    const Vector6d e =
        (inv * a.T_prev_curr * SE3d::Exp(da) * b.T_prev_curr * SE3d::Exp(db))
            .Log();
    cov += e * e.transpose();
  }
  cov /= samples;
  // Sampling error of a variance ~ sqrt(2 / samples) relative (0.7 %), and
  // the first-order model is exact to ~|sigma|^2: 4 % of the largest entry.
  const double scale = ab.covariance.diagonal().maxCoeff();
  EXPECT_LT((cov - ab.covariance).cwiseAbs().maxCoeff(), 0.04 * scale)
      << "sampled\n"
      << cov << "\nmodel\n"
      << ab.covariance;
  // Not the naive sum (the rotation of a moves b's translation).
  EXPECT_GT((a.covariance + b.covariance - cov).cwiseAbs().maxCoeff(),
            0.1 * scale);
}

TEST(OdometryChainTest, ChainsEveryRejectedFrame) {
  Vector6d s = Vector6d::Constant(0.01);
  Vector6d x1, x2, x3;
  x1 << 0.1, 0, 0, 0, 0, 0.1;
  x2 << 0.1, 0.01, 0, 0, 0, -0.05;
  x3 << 0.12, 0, 0, 0, 0, 0.02;
  const OdometryMeasurement m1 = Odometry(x1, s), m2 = Odometry(x2, s),
                            m3 = Odometry(x3, s);
  OdometryChain chain;
  EXPECT_FALSE(chain.pending());
  EXPECT_LT((chain.Chain(m3)->T_prev_curr.translation() -
             m3.T_prev_curr.translation())
                .norm(),
            1e-15);
  chain.AddRejected(m1, Eigen::Vector2d(1.0, 0.0), 0.1);
  chain.AddRejected(m2, Eigen::Vector2d(1.0, 0.0), 0.1);
  const std::optional<OdometryMeasurement> c = chain.Chain(m3);
  ASSERT_TRUE(c.has_value());
  const SE3d expected = m1.T_prev_curr * m2.T_prev_curr * m3.T_prev_curr;
  EXPECT_LT((c->T_prev_curr.translation() - expected.translation()).norm(),
            1e-12);
  EXPECT_LT(c->T_prev_curr.rotation().angularDistance(expected.rotation()),
            1e-12);
  // A rejected frame whose own odometry is NaN: the executed velocity's
  // unicycle motion over dt.
  OdometryChain fallback;
  OdometryMeasurement bad = m1;
  bad.T_prev_curr.translation().x() = std::nan("");
  fallback.AddRejected(bad, Eigen::Vector2d(1.0, 0.5), 0.1);
  const std::optional<OdometryMeasurement> f = fallback.Chain(m3);
  ASSERT_TRUE(f.has_value());
  const SE3d arc =
      FromPlanar(0.1 * std::cos(0.025), 0.1 * std::sin(0.025), 0.05);
  const SE3d fe = arc * m3.T_prev_curr;
  EXPECT_LT((f->T_prev_curr.translation() - fe.translation()).norm(), 1e-12);
  EXPECT_GT(f->covariance(0, 0), 0.05 * 0.05);
  fallback.Reset();
  EXPECT_FALSE(fallback.pending());
}

// In the closed loop: a frame with a NaN point is rejected by the estimator,
// and the next frame's pose still matches the truth, because its odometry is
// chained from the last accepted frame (GPS off, so odometry carries the
// pose, and the frames after it carry no points; unchained, the estimate
// loses the rejected step's motion, ~0.1 m at 1 m/s).
TEST(DynoJeppControllerTest, RejectedFrameDoesNotBreakTheOdometryChain) {
  OccupancyGrid map;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &map);
  scenario.config.landmarks.spacing = 1.0;
  scenario.config.landmarks.heights = {0.5, 1.3};
  const Esdf esdf(map);
  sim::Simulator simulator(scenario.config, map);
  SimAdapterOptions adapter;
  adapter.use_gps = false;
  DynoJeppController controller(
      SimDynoJeppConfig(scenario.config, map.resolution),
      scenario.config,
      &esdf,
      adapter);
  const int rejected = 30;
  for (int k = 0; k < rejected + 3; ++k) {
    sim::Frame frame = simulator.frame();
    if (k == rejected) {
      ASSERT_FALSE(frame.static_points.empty());
      frame.static_points[0].p_camera.x() = std::nan("");
    } else if (k > rejected) {
      frame.static_points.clear();  // odometry alone carries the pose
    }
    simulator.Step(controller.Compute(frame));
    const StepResult& r = controller.results().back();
    if (k == rejected) {
      EXPECT_FALSE(r.ok);
      EXPECT_NE(r.reason.find("estimation"), std::string::npos) << r.reason;
    } else {
      EXPECT_TRUE(r.ok) << "step " << k << ": " << r.reason;
    }
  }
  const auto& truth = simulator.ground_truth();
  const std::vector<int64_t> frames = controller.system().estimator().Frames();
  EXPECT_EQ(std::count(frames.begin(), frames.end(), rejected), 0);
  for (int k = rejected + 1; k < rejected + 3; ++k) {
    const SE3d X = controller.system().estimator().Pose(k).value();
    const double error =
        (X.translation() - truth[k].T_world_body.translation()).norm();
    std::cout << "frame " << k << " after the rejected frame " << rejected
              << ": position error " << error << " m (speed "
              << truth[k].ego_twist.v << " m/s)\n";
    // Odometry sigma 1 cm per axis and step: 3 steps of odometry alone.
    EXPECT_LT(error, 0.04);
  }
}

}  // namespace
}  // namespace dynojepp
