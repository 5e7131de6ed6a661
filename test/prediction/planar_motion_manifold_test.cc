#include "dynojepp/prediction/planar_motion_manifold.h"

#include <random>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;

Vector7d RandomMotion(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  q.normalize();
  Vector7d x;
  x << 5 * n(*rng), 5 * n(*rng), n(*rng), q.x(), q.y(), q.z(), q.w();
  return x;
}

TEST(PlanarMotionManifoldTest, PlusMovesOnlyTheInPlaneDegreesOfFreedom) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 0.5);
  const PlanarMotionManifold m;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector7d x = RandomMotion(&rng);
    const Eigen::Vector3d delta(n(rng), n(rng), n(rng));
    Vector7d y;
    ASSERT_TRUE(m.Plus(x.data(), delta.data(), y.data()));
    // Independent reference: y = (Rz(dtheta) R, t + (dx, dy, 0)).
    const Eigen::Quaterniond qx(x[6], x[3], x[4], x[5]);
    const Eigen::Quaterniond qy(y[6], y[3], y[4], y[5]);
    const Eigen::Quaterniond ref = Eigen::Quaterniond(Eigen::AngleAxisd(
                                       delta[2], Eigen::Vector3d::UnitZ())) *
                                   qx;
    EXPECT_LT(qy.angularDistance(ref), 1e-12);
    EXPECT_NEAR(y[0], x[0] + delta[0], 1e-12);
    EXPECT_NEAR(y[1], x[1] + delta[1], 1e-12);
    EXPECT_EQ(y[2], x[2]);
    // The tilt from the world z axis is unchanged.
    EXPECT_NEAR((qy * Eigen::Vector3d::UnitZ()).z(),
                (qx * Eigen::Vector3d::UnitZ()).z(),
                1e-12);
    Eigen::Vector3d back;
    ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
    EXPECT_LT((back - delta).norm(), 1e-9);
  }
}

TEST(PlanarMotionManifoldTest, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(11);
  const PlanarMotionManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d x = RandomMotion(&rng);
    Eigen::Matrix<double, 7, 3, Eigen::RowMajor> J;
    ASSERT_TRUE(m.PlusJacobian(x.data(), J.data()));
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      Vector7d yp, ym;
      d[c] = h;
      m.Plus(x.data(), d.data(), yp.data());
      d[c] = -h;
      m.Plus(x.data(), d.data(), ym.data());
      EXPECT_LT(((yp - ym) / (2 * h) - J.col(c)).norm(), 1e-8) << c;
    }
    Eigen::Matrix<double, 3, 7, Eigen::RowMajor> M;
    ASSERT_TRUE(m.MinusJacobian(x.data(), M.data()));
    EXPECT_LT((M * J - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace dynojepp
