// Links against the installed dynojepp and solves a tiny directed problem:
// the estimated block must not move because of the downstream factor.
#include <cmath>
#include <cstdio>

#include "ceres/ceres.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/graph/directed_cost_function.h"

namespace {

struct Difference {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0] - T(1.0);
    return true;
  }
};

struct Prior {
  explicit Prior(double mean) : mean(mean) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - T(mean);
    return true;
  }
  double mean;
};

}  // namespace

int main() {
  double estimate = 0.0;
  double plan = 0.0;
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior(2.0)),
      nullptr,
      &estimate);
  // The plan wants to sit at estimate + 1 and, separately, at 10.
  problem.AddResidualBlock(
      dynojepp::MakeDirected(
          new ceres::AutoDiffCostFunction<Difference, 1, 1, 1>(new Difference),
          {0}),
      nullptr,
      &estimate,
      &plan);
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior(10.0)),
      nullptr,
      &plan);
  ceres::Solver::Options options;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  const dynojepp::SE3d identity;
  const bool ok = std::abs(estimate - 2.0) < 1e-6 &&
                  std::abs(plan - 6.5) < 1e-6 &&
                  identity.Log().norm() == 0.0;
  std::printf("consumer: estimate %.9f plan %.9f -> %s\n",
              estimate,
              plan,
              ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
