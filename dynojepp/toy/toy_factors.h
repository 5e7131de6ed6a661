// The Euclidean factors of the toy problems (paper Sec. IV; DESIGN.md §2),
// for blocks of N coordinates. Each is whitened by an isotropic sigma.
#ifndef DYNOJEPP_TOY_TOY_FACTORS_H_
#define DYNOJEPP_TOY_TOY_FACTORS_H_

#include <array>

#include "ceres/autodiff_cost_function.h"
#include "ceres/jet.h"

namespace dynojepp {

// Prior:  r = (x - z) / sigma                                        [N]
// Blocks: x [N].
template <int N>
struct PointPriorFactor {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = (x[i] - T(z[i])) / T(sigma);
    return true;
  }
  static ceres::CostFunction* Create(const std::array<double, N>& z,
                                     double sigma) {
    return new ceres::AutoDiffCostFunction<PointPriorFactor, N, N>(
        new PointPriorFactor{z, sigma});
  }
  std::array<double, N> z;
  double sigma;
};

// Relative measurement:  r = (b - a - z) / sigma                      [N]
// Blocks: a [N], b [N]. Odometry (a = X_{k-1}, b = X_k), a point measurement
// (a = X, b = m, z = the measured offset) and the constant-velocity model
// (a = X_i, b = X_{i+1}, z = v dt) of the paper's toy example.
template <int N>
struct PointBetweenFactor {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = (b[i] - a[i] - T(z[i])) / T(sigma);
    return true;
  }
  static ceres::CostFunction* Create(const std::array<double, N>& z,
                                     double sigma) {
    return new ceres::AutoDiffCostFunction<PointBetweenFactor, N, N, N>(
        new PointBetweenFactor{z, sigma});
  }
  std::array<double, N> z;
  double sigma;
};

// Static obstacle hinge (paper Eq. 10 with a disc obstacle):
//   r = max(0, d - |x - o|) / sigma                                   [1]
// Blocks: x [N]. d = obstacle radius + safety margin. Not differentiable at
// x = o and at |x - o| = d (the hinge's kink); C^1 elsewhere.
template <int N>
struct DiscHingeFactor {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    using ceres::sqrt;
    using std::sqrt;
    T squared(0.0);
    for (int i = 0; i < N; ++i) {
      const T diff = x[i] - T(o[i]);
      squared += diff * diff;
    }
    const T violation = T(d) - sqrt(squared);
    r[0] = violation > T(0.0) ? violation / T(sigma) : T(0.0);
    return true;
  }
  static ceres::CostFunction* Create(const std::array<double, N>& o,
                                     double d,
                                     double sigma) {
    return new ceres::AutoDiffCostFunction<DiscHingeFactor, 1, N>(
        new DiscHingeFactor{o, d, sigma});
  }
  std::array<double, N> o;
  double d;
  double sigma;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_TOY_TOY_FACTORS_H_
