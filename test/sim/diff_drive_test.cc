#include "dynojepp/sim/diff_drive.h"

#include <cmath>
#include <random>

#include "dynojepp/geometry/se2.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace sim {
namespace {

// The textbook closed form of the arc (difference of sines).
PlanarPose ClosedForm(const PlanarPose& p, double v, double w, double dt) {
  PlanarPose out;
  const double theta1 = p.theta + w * dt;
  out.x = p.x + v / w * (std::sin(theta1) - std::sin(p.theta));
  out.y = p.y - v / w * (std::cos(theta1) - std::cos(p.theta));
  out.theta = WrapAngle(theta1);
  return out;
}

// Classical RK4 on the unicycle ODE with many small steps.
PlanarPose Rk4(PlanarPose p, double v, double w, double dt, int n) {
  const double h = dt / n;
  auto f = [&](double theta, double* dx, double* dy) {
    *dx = v * std::cos(theta);
    *dy = v * std::sin(theta);
  };
  for (int i = 0; i < n; ++i) {
    double k1x, k1y, k2x, k2y, k3x, k3y, k4x, k4y;
    f(p.theta, &k1x, &k1y);
    f(p.theta + 0.5 * h * w, &k2x, &k2y);
    f(p.theta + 0.5 * h * w, &k3x, &k3y);
    f(p.theta + h * w, &k4x, &k4y);
    p.x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    p.y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
    p.theta += h * w;
  }
  p.theta = WrapAngle(p.theta);
  return p;
}

TEST(DiffDriveTest, ArcMatchesClosedFormAndRk4) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const PlanarPose p{5 * u(rng), 5 * u(rng), M_PI * u(rng)};
    const double v = 2.0 * u(rng);
    const double w = 3.0 * u(rng);
    const double dt = 0.05 + 0.5 * std::abs(u(rng));
    if (std::abs(w * dt) < 1e-3) continue;
    const PlanarPose a = IntegrateDiffDrive(p, {v, w}, dt);
    const PlanarPose b = ClosedForm(p, v, w, dt);
    const PlanarPose c = Rk4(p, v, w, dt, 2000);
    EXPECT_NEAR(a.x, b.x, 1e-12);
    EXPECT_NEAR(a.y, b.y, 1e-12);
    EXPECT_NEAR(WrapAngle(a.theta - b.theta), 0.0, 1e-14);
    EXPECT_NEAR(a.x, c.x, 1e-11);
    EXPECT_NEAR(a.y, c.y, 1e-11);
  }
}

TEST(DiffDriveTest, StraightLineAndSmallTurnAreContinuous) {
  const PlanarPose p{1.0, 2.0, 0.3};
  const PlanarPose straight = IntegrateDiffDrive(p, {0.8, 0.0}, 0.1);
  EXPECT_DOUBLE_EQ(straight.x, 1.0 + 0.08 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(straight.y, 2.0 + 0.08 * std::sin(0.3));
  EXPECT_DOUBLE_EQ(straight.theta, 0.3);
  // Just either side of the straight-line switch the results agree with RK4.
  for (double w : {1e-12, 5e-9, 2e-8, 1e-6, 1e-4}) {
    const PlanarPose a = IntegrateDiffDrive(p, {0.8, w}, 0.1);
    const PlanarPose c = Rk4(p, 0.8, w, 0.1, 200);
    EXPECT_NEAR(a.x, c.x, 1e-13) << w;
    EXPECT_NEAR(a.y, c.y, 1e-13) << w;
  }
}

TEST(DiffDriveTest, TurnInPlaceAndFullCircle) {
  const PlanarPose p{1.0, 1.0, 0.0};
  const PlanarPose spin = IntegrateDiffDrive(p, {0.0, 1.0}, 0.5);
  EXPECT_DOUBLE_EQ(spin.x, 1.0);
  EXPECT_DOUBLE_EQ(spin.y, 1.0);
  EXPECT_DOUBLE_EQ(spin.theta, 0.5);
  // A full circle of radius v / w returns to the start.
  const PlanarPose circle = IntegrateDiffDrive(p, {1.0, 2.0 * M_PI}, 1.0);
  EXPECT_NEAR(circle.x, 1.0, 1e-12);
  EXPECT_NEAR(circle.y, 1.0, 1e-12);
  // A half circle ends at the diameter's other end.
  const PlanarPose half = IntegrateDiffDrive(p, {1.0, M_PI}, 1.0);
  EXPECT_NEAR(half.x, 1.0, 1e-12);
  EXPECT_NEAR(half.y, 1.0 + 2.0 / M_PI, 1e-12);
  EXPECT_NEAR(std::abs(half.theta), M_PI, 1e-12);
}

TEST(DiffDriveTest, SubstepsComposeToTheFullStep) {
  const PlanarPose p{0.0, 0.0, 1.0};
  const Twist2 t{0.7, -1.3};
  PlanarPose q = p;
  for (int i = 0; i < 10; ++i) q = IntegrateDiffDrive(q, t, 0.01);
  const PlanarPose r = IntegrateDiffDrive(p, t, 0.1);
  EXPECT_NEAR(q.x, r.x, 1e-14);
  EXPECT_NEAR(q.y, r.y, 1e-14);
  EXPECT_NEAR(q.theta, r.theta, 1e-14);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp
