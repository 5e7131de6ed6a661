// Shared helpers of the estimation factor tests: the three kinds of states at
// which every Jacobian is checked, and a Jacobian check with the
// SE3Manifold on pose blocks: autodiff Jacobians compared in the tangent
// space against numeric differences of the same cost function.
#ifndef DYNOJEPP_TEST_FACTORS_ESTIMATION_JACOBIAN_CHECK_H_
#define DYNOJEPP_TEST_FACTORS_ESTIMATION_JACOBIAN_CHECK_H_

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace testing_util {

enum class StateKind { kIdentity, kNearIdentity, kRandom };

inline std::string StateKindName(
    const ::testing::TestParamInfo<StateKind>& info) {
  switch (info.param) {
    case StateKind::kIdentity:
      return "Identity";
    case StateKind::kNearIdentity:
      return "NearIdentity";
    case StateKind::kRandom:
      return "Random";
  }
  return "Unknown";
}

// Scale of random tangent vectors for each state kind.
inline double Scale(StateKind kind) {
  switch (kind) {
    case StateKind::kIdentity:
      return 0.0;
    case StateKind::kNearIdentity:
      return 1e-8;
    case StateKind::kRandom:
      return 1.0;
  }
  return 0.0;
}

inline Vector6d RandomTangent(std::mt19937* rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi[i] = scale * n(*rng);
  return xi;
}

inline SE3d RandomPose(std::mt19937* rng, StateKind kind) {
  return SE3d::Exp(RandomTangent(rng, Scale(kind)));
}

inline Eigen::Vector3d RandomPoint(std::mt19937* rng, StateKind kind) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double s = kind == StateKind::kRandom ? 3.0 : Scale(kind);
  return Eigen::Vector3d(s * n(*rng), s * n(*rng), s * n(*rng));
}

// A random upper-triangular square-root information (identity unless random).
template <int N>
Eigen::Matrix<double, N, N> RandomSqrtInfo(std::mt19937* rng, StateKind kind) {
  Eigen::Matrix<double, N, N> S = Eigen::Matrix<double, N, N>::Identity();
  if (kind != StateKind::kRandom) return S;
  std::uniform_real_distribution<double> u(0.5, 2.0);
  for (int r = 0; r < N; ++r) {
    S(r, r) = u(*rng);
    for (int c = r + 1; c < N; ++c) S(r, c) = u(*rng) - 1.25;
  }
  return S;
}

inline std::vector<double> PoseArray(const SE3d& pose) {
  std::vector<double> a(7);
  pose.ToArray(a.data());
  return a;
}

using MatrixRM =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Checks the Jacobians of `cost` at `blocks`; is_pose[i] selects the
// SE3Manifold for block i (Euclidean otherwise). The cost's Jacobians, mapped
// to the tangent space with the manifold's PlusJacobian, are compared against
// central differences taken in the tangent space through Plus (step 1e-6);
// an entry passes when |J - J_numeric| <= 1e-6 * (1 + max|J|) (a purely
// relative test rejects exact zeros against round-off). Returns the worst
// scaled error.
inline double ExpectJacobiansMatchNumeric(
    const ceres::CostFunction& cost,
    std::vector<std::vector<double>> blocks,
    const std::vector<bool>& is_pose) {
  const int n_res = cost.num_residuals();
  const size_t n_blocks = blocks.size();
  EXPECT_EQ(cost.parameter_block_sizes().size(), n_blocks);
  std::vector<const double*> params;
  for (auto& b : blocks) params.push_back(b.data());
  std::vector<double> r0(n_res);
  std::vector<MatrixRM> J_ambient(n_blocks);
  std::vector<double*> jac_ptrs;
  for (size_t i = 0; i < n_blocks; ++i) {
    J_ambient[i].resize(n_res, blocks[i].size());
    jac_ptrs.push_back(J_ambient[i].data());
  }
  EXPECT_TRUE(cost.Evaluate(params.data(), r0.data(), jac_ptrs.data()));
  constexpr double kStep = 1e-6;
  double worst = 0.0;
  for (size_t i = 0; i < n_blocks; ++i) {
    const int ambient = static_cast<int>(blocks[i].size());
    const int tangent = is_pose[i] ? 6 : ambient;
    MatrixRM P = MatrixRM::Identity(ambient, tangent);
    if (is_pose[i])
      SharedSE3Manifold()->PlusJacobian(blocks[i].data(), P.data());
    const MatrixRM J = J_ambient[i] * P;
    MatrixRM N(n_res, tangent);
    const std::vector<double> x = blocks[i];
    for (int j = 0; j < tangent; ++j) {
      std::vector<double> rp(n_res), rm(n_res), delta(tangent, 0.0);
      for (int sign : {1, -1}) {
        delta[j] = sign * kStep;
        if (is_pose[i]) {
          SharedSE3Manifold()->Plus(x.data(), delta.data(), blocks[i].data());
        } else {
          for (int k = 0; k < ambient; ++k) blocks[i][k] = x[k] + delta[k];
        }
        EXPECT_TRUE(cost.Evaluate(
            params.data(), sign > 0 ? rp.data() : rm.data(), nullptr));
      }
      blocks[i] = x;
      for (int r = 0; r < n_res; ++r) N(r, j) = (rp[r] - rm[r]) / (2 * kStep);
    }
    EXPECT_TRUE(J.allFinite()) << "block " << i;
    const double scale = 1.0 + J.cwiseAbs().maxCoeff();
    const double err = (J - N).cwiseAbs().maxCoeff() / scale;
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << "block " << i << "\nanalytic\n"
                         << J << "\nnumeric\n"
                         << N;
  }
  return worst;
}

}  // namespace testing_util
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_FACTORS_ESTIMATION_JACOBIAN_CHECK_H_
