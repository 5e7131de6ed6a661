#include "dynojepp/geometry/se3.h"

#include <cmath>
#include <random>

#include "ceres/jet.h"
#include "dynojepp/geometry/se2.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vector6d RandomTangent(std::mt19937* rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi[i] = u(*rng);
  Eigen::Vector3d axis(u(*rng), u(*rng), u(*rng));
  axis.normalize();
  xi.tail<3>() = axis * (max_angle * std::abs(u(*rng)));
  return xi;
}

// Reference exponential by the matrix exponential's power series of the 4x4
// twist matrix, summed to convergence: independent of the closed forms.
Eigen::Matrix4d SeriesExp(const Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.block<3, 3>(0, 0) = internal::Hat(Eigen::Vector3d(xi.tail<3>()));
  X.block<3, 1>(0, 3) = xi.head<3>();
  Eigen::Matrix4d result = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 60; ++k) {
    term = term * X / k;
    result += term;
  }
  return result;
}

Eigen::Matrix4d ToMatrix(const SE3d& T) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = T.rotation().toRotationMatrix();
  m.block<3, 1>(0, 3) = T.translation();
  return m;
}

TEST(SE3Test, IdentityExpLog) {
  EXPECT_EQ(SE3d::Exp(Vector6d::Zero()).Log().norm(), 0.0);
  EXPECT_EQ(SE3d().Log().norm(), 0.0);
}

TEST(SE3Test, ExpMatchesPowerSeries) {
  std::mt19937 rng(7);
  for (double max_angle : {1e-8, 1e-4, 0.09, 0.11, 1.0, 3.0}) {
    for (int i = 0; i < 50; ++i) {
      const Vector6d xi = RandomTangent(&rng, max_angle);
      const Eigen::Matrix4d expected = SeriesExp(xi);
      const Eigen::Matrix4d actual = ToMatrix(SE3d::Exp(xi));
      EXPECT_LT((expected - actual).norm(), 1e-13) << xi.transpose();
    }
  }
}

TEST(SE3Test, LogOfExpRoundTrips) {
  std::mt19937 rng(11);
  // Identity neighbourhood, the Taylor-branch boundary (0.1 rad), random, and
  // rotations just short of pi.
  for (double max_angle : {1e-8, 1e-6, 0.0999, 0.1001, 2.0}) {
    for (int i = 0; i < 100; ++i) {
      const Vector6d xi = RandomTangent(&rng, max_angle);
      const Vector6d back = SE3d::Exp(xi).Log();
      EXPECT_LT((back - xi).norm(), 1e-12 * (1.0 + xi.norm()))
          << xi.transpose();
    }
  }
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    Vector6d xi;
    xi << 0.3, -0.2, 0.5, 0.0, 0.0, 0.0;
    xi.tail<3>() = Eigen::Vector3d(1, 2, -1).normalized() * (kPi - eps);
    const Vector6d back = SE3d::Exp(xi).Log();
    EXPECT_LT((back - xi).norm(), 1e-8) << "eps " << eps;
  }
}

TEST(SE3Test, ExpOfLogRoundTripsIncludingNearPi) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    const SE3d T(q, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 5.0);
    const SE3d back = SE3d::Exp(T.Log());
    EXPECT_LT((ToMatrix(back) - ToMatrix(T)).norm(), 1e-12);
  }
  // Exactly pi about an axis: q.w() = 0.
  const SE3d half_turn(Eigen::Quaterniond(0.0, 0.0, 0.0, 1.0),
                       Eigen::Vector3d(1.0, 2.0, 3.0));
  const Vector6d xi = half_turn.Log();
  EXPECT_NEAR(xi.tail<3>().norm(), kPi, 1e-15);
  EXPECT_LT((ToMatrix(SE3d::Exp(xi)) - ToMatrix(half_turn)).norm(), 1e-12);
}

TEST(SE3Test, LogTakesTheShortWayForEitherQuaternionSign) {
  const SE3d T = SE3d::Exp((Vector6d() << 1, 2, 3, 0.2, -0.1, 0.3).finished());
  SE3d flipped = T;
  flipped.rotation().coeffs() *= -1.0;
  EXPECT_LT((T.Log() - flipped.Log()).norm(), 1e-14);
}

TEST(SE3Test, GroupOperations) {
  std::mt19937 rng(5);
  for (int i = 0; i < 20; ++i) {
    const SE3d a = SE3d::Exp(RandomTangent(&rng, 2.0));
    const SE3d b = SE3d::Exp(RandomTangent(&rng, 2.0));
    EXPECT_LT((ToMatrix(a * b) - ToMatrix(a) * ToMatrix(b)).norm(), 1e-13);
    EXPECT_LT((ToMatrix(a.inverse()) - ToMatrix(a).inverse()).norm(), 1e-12);
    const Eigen::Vector3d p(0.3, -1.0, 2.0);
    EXPECT_LT((a * p - (ToMatrix(a) * p.homogeneous()).head<3>()).norm(),
              1e-13);
    double block[kPoseSize];
    a.ToArray(block);
    EXPECT_LT((ToMatrix(SE3d::FromArray(block)) - ToMatrix(a)).norm(), 0.0 + 1e-15);
  }
}

// Derivatives of Log through Jets at identity must be finite and equal the
// exact ones (identity of d Log(Exp(xi)) / d xi at xi = 0).
TEST(SE3Test, JetDerivativesOfLogAtIdentity) {
  using J = ceres::Jet<double, 6>;
  Eigen::Matrix<J, 6, 1> xi;
  for (int i = 0; i < 6; ++i) xi[i] = J(0.0, i);
  const Eigen::Matrix<J, 6, 1> back = SE3<J>::Exp(xi).Log();
  for (int r = 0; r < 6; ++r) {
    EXPECT_EQ(back[r].a, 0.0);
    for (int c = 0; c < 6; ++c) {
      EXPECT_NEAR(back[r].v[c], r == c ? 1.0 : 0.0, 1e-15);
    }
  }
}

TEST(SE2Test, WrapAngle) {
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(0.25 + 8 * kPi), 0.25, 1e-13);
  EXPECT_NEAR(WrapAngle(kPi), kPi, 1e-15);
}

TEST(SE2Test, PlanarRoundTrip) {
  for (double yaw : {-3.1, -1.0, 0.0, 0.5, 3.1}) {
    const SE3d T = FromPlanar(1.5, -2.0, yaw);
    const Eigen::Vector3d x = ToPlanar(T);
    EXPECT_NEAR(x[0], 1.5, 1e-15);
    EXPECT_NEAR(x[1], -2.0, 1e-15);
    EXPECT_NEAR(WrapAngle(x[2] - yaw), 0.0, 1e-14);
  }
  // A tilted body keeps the heading of its x axis projected on the ground.
  const SE3d tilted =
      FromPlanar(0.0, 0.0, 0.7) *
      SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY())),
           Eigen::Vector3d::Zero());
  const Eigen::Vector3d forward = tilted.rotation() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(ToPlanar(tilted)[2], std::atan2(forward.y(), forward.x()), 1e-14);
}

}  // namespace
}  // namespace dynojepp
