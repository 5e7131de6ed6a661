// The closed-form SE(3) Jacobians (geometry/se3_jacobians.h) against
// automatic differentiation of SE3::Log / SE3::Exp.
#include "dynojepp/geometry/se3_jacobians.h"

#include <random>
#include <vector>

#include "ceres/jet.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// d Log(Exp(xi) Exp(d)) / d d at d = 0 by automatic differentiation.
Matrix6d AutodiffRightJacobianInverse(const Vector6d& xi) {
  using Jet = ceres::Jet<double, 6>;
  Eigen::Matrix<Jet, 6, 1> d;
  for (int i = 0; i < 6; ++i) d[i] = Jet(0.0, i);
  const SE3<Jet> E = SE3d::Exp(xi).cast<Jet>();
  const Eigen::Matrix<Jet, 6, 1> e = (E * SE3<Jet>::Exp(d)).Log();
  Matrix6d A;
  for (int r = 0; r < 6; ++r) A.row(r) = e[r].v.transpose();
  return A;
}

TEST(SE3RightJacobianInverse, MatchesAutodiff) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  // Rotation angles across the series switch (|phi|^2 = 1e-2) and up to
  // nearly pi, with translations of a few metres.
  const std::vector<double> angles = {
      0.0, 1e-8, 1e-4, 0.05, 0.0999, 0.1001, 0.3, 1.0, 2.0, 3.0, 3.1};
  int checked = 0;
  for (double angle : angles) {
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::Vector3d axis(n(rng), n(rng), n(rng));
      axis.normalize();
      Vector6d xi;
      xi << 3.0 * n(rng), 3.0 * n(rng), 3.0 * n(rng), angle * axis;
      const Matrix6d a = SE3RightJacobianInverse(xi);
      const Matrix6d b = AutodiffRightJacobianInverse(xi);
      EXPECT_LT((a - b).norm(), 1e-10 * (1.0 + b.norm()))
          << "angle " << angle << "\n"
          << a << "\n\n"
          << b;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 55);
}

// T Exp(xi) T^{-1} = Exp(Ad(T) xi), for random poses and tangents.
TEST(SE3Adjoint, ConjugatesExp) {
  std::mt19937 rng(18);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vector6d t, xi;
    for (int i = 0; i < 6; ++i) t[i] = 2.0 * n(rng);
    for (int i = 0; i < 6; ++i) xi[i] = 0.5 * n(rng);
    const SE3d T = SE3d::Exp(t);
    const SE3d lhs = T * SE3d::Exp(xi) * T.inverse();
    const SE3d rhs = SE3d::Exp(SE3Adjoint(T) * xi);
    EXPECT_LT((lhs.inverse() * rhs).Log().norm(), 1e-12) << trial;
  }
}

}  // namespace
}  // namespace dynojepp
