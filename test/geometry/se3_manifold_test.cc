#include "dynojepp/geometry/se3_manifold.h"

#include <random>

#include "ceres/manifold_test_utils.h"
#include "dynojepp/geometry/se3.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ceres::Vector;
using namespace ceres;  // The invariant matchers live in ::ceres.

Vector RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(*rng), u(*rng), u(*rng), u(*rng));
  q.normalize();
  Vector x(7);
  SE3d(q, Eigen::Vector3d(u(*rng), u(*rng), u(*rng)) * 3.0).ToArray(x.data());
  return x;
}

// y in the same quaternion hemisphere as x: the ambient vector is unique only
// up to the quaternion's sign (see se3_manifold.h).
Vector SameHemisphere(const Vector& x, Vector y) {
  if (x.tail<4>().dot(y.tail<4>()) < 0.0) y.tail<4>() *= -1.0;
  return y;
}

TEST(SE3ManifoldTest, InvariantsHoldAtRandomPoints) {
  const dynojepp::SE3Manifold manifold;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    const Vector x = RandomPose(&rng);
    const Vector y = SameHemisphere(x, RandomPose(&rng));
    Vector delta(6);
    for (int i = 0; i < 6; ++i) delta[i] = u(rng);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

TEST(SE3ManifoldTest, InvariantsHoldAtIdentityAndSmallSteps) {
  const SE3Manifold manifold;
  Vector x(7);
  SE3d().ToArray(x.data());
  for (double scale : {1e-8, 1e-4, 0.1}) {
    Vector delta(6);
    delta << 1, -2, 0.5, 0.3, -0.7, 0.2;
    delta *= scale;
    Vector y(7);
    manifold.Plus(x.data(), delta.data(), y.data());
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

TEST(SE3ManifoldTest, PlusIsRightMultiplicationByExp) {
  const SE3Manifold manifold;
  std::mt19937 rng(9);
  const Vector x = RandomPose(&rng);
  Vector6d delta;
  delta << 0.1, 0.2, -0.3, 0.4, -0.5, 0.6;
  Vector result(7);
  ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), result.data()));
  const SE3d expected = SE3d::FromArray(x.data()) * SE3d::Exp(delta);
  Vector expected_array(7);
  expected.ToArray(expected_array.data());
  EXPECT_LT((result - expected_array).norm(), 1e-14);
}

}  // namespace
}  // namespace dynojepp
