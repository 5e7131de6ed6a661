#ifndef DYNOJEPP_TEST_GRAPH_POSE_CHAIN_H_
#define DYNOJEPP_TEST_GRAPH_POSE_CHAIN_H_

#include <random>

#include "../factors/estimation_jacobian_check.h"
#include "dynojepp/factors/odometry_factor.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/window.h"

namespace dynojepp {
namespace testing_util {

// Adds the poses x_0 .. x_{poses-1} to `w` (estimation module, frame k): a
// true chain from the identity whose steps move `forward` m along x with
// small random sideways, vertical and rotational parts (yaw ~0.1 rad), each
// block started 0.02-sized random tangent off its true pose, and
// consecutive poses joined by odometry factors of the true steps
// (information 20 I). The marginaliser tests' common scene skeleton.
inline void AddPoseChain(int poses,
                         double forward,
                         std::mt19937* rng,
                         Window* w) {
  std::normal_distribution<double> n(0.0, 1.0);
  SE3d pose;
  for (int k = 0; k < poses; ++k) {
    Vector6d v;
    v << forward, 0.05 * n(*rng), 0.02 * n(*rng), 0.01 * n(*rng),
        0.01 * n(*rng), 0.1 + 0.05 * n(*rng);
    if (k > 0) pose = pose * SE3d::Exp(v);
    const SE3d init = pose * SE3d::Exp(0.02 * RandomTangent(rng, 1.0));
    double a[7];
    init.ToArray(a);
    w->AddBlock({'x', k}, Module::kEstimation, k, 7, a, SharedSE3Manifold());
    if (k > 0) {
      w->AddFactor(
          Module::kEstimation,
          OdometryFactor::Create(SE3d::Exp(v), 20.0 * Matrix6d::Identity()),
          nullptr,
          std::vector<Key>{{'x', k - 1}, {'x', k}});
    }
  }
}

}  // namespace testing_util
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_GRAPH_POSE_CHAIN_H_
